// Store archives: studies, their points and their runs in one compressed, checksummed file,
// so that results move between machines (a cluster's into a laptop's dashboard, a long study
// across sessions) and can be committed. Format and merge rules: orchestrator/README.md
// ("Archives"). Checkpoints are never archived: a finished run needs none, and a run that was
// not finished is archived as a request only (computed again, from its start, where wanted).
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace wetsweep {

class Store;

// Why an archive was refused. The message names the file's problem in words; nothing has
// been written to any store when this is thrown.
class ArchiveError : public std::runtime_error {
public:
    enum class Kind {
        not_archive,  // not a wetsweep archive at all (another file type, empty)
        unsupported,  // a wetsweep archive of a newer (or unknown) format or store schema
        damaged,      // truncated, checksum mismatch, undecodable, malformed content
        conflict,     // fine, but disagrees with the store (a matched study's point differs)
        needs_base,   // a continuation whose base's runs the store does not hold: import the base first
        invalid,      // well-formed, but a row holds what a store cannot (a bad spec, a wrong type, an id
                      // out of range, a JSON value beyond the stored bounds): `field` names it
        too_large,    // its content, once decompressed, would be above the limits (ArchiveLimits)
    };
    ArchiveError(Kind k, const std::string& what, std::string field_ = "")
        : std::runtime_error(what), kind(k), field(std::move(field_)) {}
    Kind kind;
    std::string field;  // for invalid: the row and column, as "studies[0].spec_json" ("" otherwise)
};

// Format 1: an archive that holds all it needs. Format 2: a continuation, which leaves out the
// finished runs of the archives it continues and names them (its base); every other byte means
// the same. Full archives are still written as format 1, which every wetsweep reads.
constexpr std::uint32_t kArchiveFormat = 2;  // the newest this wetsweep reads
constexpr std::uint32_t kArchiveFormatFull = 1;
// The largest payload (decompressed) read or written: a bound on memory, far above any store
// of this project (the committed results are a few MB).
constexpr std::uint64_t kArchiveMaxPayload = 512ull << 20;
// The largest payload-to-archive size ratio read. xz gives 2.45-2.53 on the committed archives
// (their JSON is mostly doubles); a limit 400 times that leaves room for any real store and
// stops a small file from announcing (and making a reader hold) a huge content.
constexpr std::uint64_t kArchiveMaxRatio = 1000;
// Ids an archive may give its studies, points and runs: 1 to 2^53 - 1, the integers a JSON
// client (a double) holds exactly and the API addresses. New rows made by the store take its
// largest id plus one (SQLite's rowid rule), so every stored id stays addressable.
constexpr std::int64_t kArchiveMaxId = (std::int64_t{1} << 53) - 1;

// Bounds of what is read, checked from the header before anything is allocated.
struct ArchiveLimits {
    std::uint64_t max_payload = kArchiveMaxPayload;  // decompressed bytes (at most kArchiveMaxPayload)
    std::uint64_t max_ratio = kArchiveMaxRatio;      // decompressed bytes per archive byte
};

// The container: header (magic, format, producer), xz-compressed payload, SHA-256 trailer.
std::string pack_archive(const std::string& payload, std::uint32_t format = kArchiveFormatFull);
// Checks and decompresses; throws ArchiveError naming what is wrong. format: the header's.
// Memory grows with what the content really decodes to, never with what the header claims.
std::string unpack_archive(const std::string& bytes, std::uint32_t* format = nullptr, const ArchiveLimits& limits = {});

struct ArchiveSummary {
    int studies = 0, points = 0, runs_done = 0, runs_pending = 0, links = 0;
    int runs_in_base = 0;  // finished runs left out because the base holds them as they are
};

// An archive the one being written continues: its file name (named in messages) and bytes.
struct ArchiveBase {
    std::string name;
    std::string bytes;
};

// The archive of the given studies (every study when ids is empty) read from the store in one
// read transaction. Deterministic: the same store content (and bases) gives the same bytes.
// With bases, a continuation: a finished run that one of them holds exactly as the store does
// travels as its key only, so each round of a long study commits only what it added. Throws
// std::runtime_error for an unknown study id, ArchiveError (naming the file) for a bad base.
std::string write_archive(Store& store, const std::vector<std::int64_t>& ids, ArchiveSummary* summary = nullptr,
                          const std::vector<ArchiveBase>& bases = {});

struct ImportCounts {
    int studies_added = 0, studies_matched = 0;
    int studies_updated = 0;  // matched, still as a continuation's base had them: the new row taken
    int points_added = 0, points_matched = 0, points_updated = 0;
    int runs_added = 0, runs_completed = 0, runs_skipped = 0;
    int runs_continued = 0;  // finished undecided here, being continued further in the archive: queued to it
    int runs_from_base = 0;  // a continuation's runs left out of it, found in the store
    int links_added = 0;
};

// An archive read and checked without a store: container, decompression, JSON, and every row
// validated as the store would take it (specs by parse_spec_text, point settings, scenes,
// states, column types, ids, the bounds of stored JSON). The costly part of an import, done
// before the store's write lock is taken. Throws ArchiveError.
class CheckedArchive {
public:
    struct Content;
    explicit CheckedArchive(std::unique_ptr<Content> c);
    CheckedArchive(CheckedArchive&&) noexcept;
    ~CheckedArchive();
    const Content& content() const { return *content_; }

private:
    std::unique_ptr<Content> content_;
};
CheckedArchive check_archive(const std::string& bytes, const ArchiveLimits& limits = {});

// Merges an archive into the store in one transaction (rules: orchestrator/README.md). The
// archive is checked entirely before the store is touched; any refusal (ArchiveError) or
// store error leaves the store as it was.
ImportCounts import_archive(Store& store, const CheckedArchive& archive);
ImportCounts import_archive(Store& store, const std::string& bytes, const ArchiveLimits& limits = {});

}  // namespace wetsweep
