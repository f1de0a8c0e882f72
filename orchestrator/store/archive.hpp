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
    };
    ArchiveError(Kind k, const std::string& what) : std::runtime_error(what), kind(k) {}
    Kind kind;
};

constexpr std::uint32_t kArchiveFormat = 1;
// The largest payload (decompressed) read or written: a bound on memory, far above any store
// of this project (the committed results are a few MB).
constexpr std::uint64_t kArchiveMaxPayload = 512ull << 20;

// The container: header (magic, format, producer), xz-compressed payload, SHA-256 trailer.
std::string pack_archive(const std::string& payload);
// Checks and decompresses; throws ArchiveError naming what is wrong.
std::string unpack_archive(const std::string& bytes);

struct ArchiveSummary {
    int studies = 0, points = 0, runs_done = 0, runs_pending = 0, links = 0;
};

// The archive of the given studies (every study when ids is empty) read from the store in one
// read transaction. Deterministic: the same store content gives the same bytes. Throws
// std::runtime_error for an unknown study id.
std::string write_archive(Store& store, const std::vector<std::int64_t>& ids, ArchiveSummary* summary = nullptr);

struct ImportCounts {
    int studies_added = 0, studies_matched = 0;
    int points_added = 0, points_matched = 0, points_updated = 0;
    int runs_added = 0, runs_completed = 0, runs_skipped = 0;
    int links_added = 0;
};

// Merges an archive into the store in one transaction (rules: orchestrator/README.md). The
// archive is checked entirely before the store is touched; any refusal (ArchiveError) or
// store error leaves the store as it was.
ImportCounts import_archive(Store& store, const std::string& bytes);

}  // namespace wetsweep
