// `wetsweep gc`: reclaims the disk of finished runs by the retention policy
// (orchestrator/daemon/retention.hpp): checkpoints the policy does not keep and left-over
// temporary files. It only reads the store (a read-only connection: no result, no series, no
// row is ever deleted) and removes files of runs that are done or failed, so it may run while
// the daemon serves the store.
#include <cstdio>
#include <string>

#include "app/commands.hpp"
#include "app/usage.hpp"
#include "orchestrator/daemon/retention.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep::app {

namespace {
std::string megabytes(std::uintmax_t bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f MB", static_cast<double>(bytes) / 1e6);
    return buf;
}
}  // namespace

int gc_command(int argc, char** argv) {
    std::string db = "wetsweep.db";
    KeepCheckpoints keep = KeepCheckpoints::Undecided;
    bool dry_run = false, verbose = false;
    try {
        for (int a = 1; a < argc; ++a) {
            const std::string arg = argv[a];
            if (arg == "--db") {
                if (a + 1 >= argc) throw UsageError("--db needs a value");
                db = argv[++a];
            } else if (arg == "--keep-checkpoints") {
                if (a + 1 >= argc) throw UsageError("--keep-checkpoints needs a value");
                const std::string v = argv[++a];
                if (!parse_keep_checkpoints(v, keep))
                    throw UsageError("--keep-checkpoints must be undecided, all or none, got '" + v + "'");
            } else if (arg == "--dry-run") {
                dry_run = true;
            } else if (arg == "--verbose") {
                verbose = true;
            } else {
                throw UsageError((arg.empty() || arg[0] != '-' ? "unexpected argument " : "unknown option ") + arg);
            }
        }
    } catch (const UsageError& e) {
        return usage_error("gc", e.what());
    }
    try {
        Store store(db, true);
        const GcReport rep = collect_garbage(store, keep, dry_run);
        int checkpoints = 0, leftovers = 0;
        std::uintmax_t ckpt_bytes = 0, left_bytes = 0;
        for (const Reclaimed& r : rep.freed) {
            if (verbose) std::printf("%s %s (run %lld, %s)\n", dry_run ? "would remove" : "removed", r.path.c_str(),
                                     static_cast<long long>(r.run_id), megabytes(r.bytes).c_str());
            (r.checkpoint ? checkpoints : leftovers) += 1;
            (r.checkpoint ? ckpt_bytes : left_bytes) += r.bytes;
        }
        std::printf("%s %s: %d checkpoints (%s) and %d temporary leftovers (%s) of %d finished runs; "
                    "%d checkpoints kept (--keep-checkpoints %s)\n",
                    dry_run ? "would free" : "freed", megabytes(rep.bytes()).c_str(), checkpoints,
                    megabytes(ckpt_bytes).c_str(), leftovers, megabytes(left_bytes).c_str(), rep.runs_seen,
                    rep.checkpoints_kept, to_string(keep));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace wetsweep::app
