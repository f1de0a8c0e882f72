// Store archives: studies, their points and their runs in one compressed, checksummed file,
// so that results move between machines (a cluster's into a laptop's dashboard, a long study
// across sessions) and can be committed. Format and merge rules: orchestrator/README.md
// ("Archives"). Checkpoints are never archived: a finished run needs none, and a run that was
// not finished is archived as a request only (computed again, from its start, where wanted).
#pragma once

#include <cstdint>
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
    };
    ArchiveError(Kind k, const std::string& what) : std::runtime_error(what), kind(k) {}
    Kind kind;
};

// Format 1: an archive that holds all it needs. Format 2: a continuation, which leaves out the
// finished runs of the archives it continues and names them (its base); every other byte means
// the same. Full archives are still written as format 1, which every wetsweep reads.
constexpr std::uint32_t kArchiveFormat = 2;  // the newest this wetsweep reads
constexpr std::uint32_t kArchiveFormatFull = 1;
// The largest payload (decompressed) read or written: a bound on memory, far above any store
// of this project (the committed results are a few MB).
constexpr std::uint64_t kArchiveMaxPayload = 512ull << 20;

// The container: header (magic, format, producer), xz-compressed payload, SHA-256 trailer.
std::string pack_archive(const std::string& payload, std::uint32_t format = kArchiveFormatFull);
// Checks and decompresses; throws ArchiveError naming what is wrong. format: the header's.
std::string unpack_archive(const std::string& bytes, std::uint32_t* format = nullptr);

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

// Merges an archive into the store in one transaction (rules: orchestrator/README.md). The
// archive is checked entirely before the store is touched; any refusal (ArchiveError) or
// store error leaves the store as it was.
ImportCounts import_archive(Store& store, const std::string& bytes);

}  // namespace wetsweep
