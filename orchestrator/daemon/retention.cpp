#include "orchestrator/daemon/retention.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <stdexcept>
#include <system_error>

namespace wetsweep {

namespace fs = std::filesystem;

namespace {
bool finished(const RunRow& r) { return r.status == RunStatus::Done || r.status == RunStatus::Failed; }

// A done undecided run may be continued to a longer horizon from its checkpoint; a failed
// one's checkpoint is not trusted (an engine error) or belongs to a run given up on.
bool keeps_checkpoint(KeepCheckpoints keep, const RunRow& r) {
    switch (keep) {
        case KeepCheckpoints::All: return true;
        case KeepCheckpoints::None: return false;
        case KeepCheckpoints::Undecided: return r.status == RunStatus::Done && r.outcome == Outcome::Undecided;
    }
    return true;
}

std::uintmax_t size_of(const fs::path& p) {
    std::error_code ec;
    const std::uintmax_t n = fs::file_size(p, ec);
    return ec ? 0 : n;
}
}  // namespace

bool parse_keep_checkpoints(const std::string& text, KeepCheckpoints& out) {
    if (text == "undecided") out = KeepCheckpoints::Undecided;
    else if (text == "all") out = KeepCheckpoints::All;
    else if (text == "none") out = KeepCheckpoints::None;
    else return false;
    return true;
}

const char* to_string(KeepCheckpoints k) {
    switch (k) {
        case KeepCheckpoints::Undecided: return "undecided";
        case KeepCheckpoints::All: return "all";
        case KeepCheckpoints::None: return "none";
    }
    return "?";
}

std::vector<Reclaimed> reclaimable(KeepCheckpoints keep, const RunRow& run) {
    std::vector<Reclaimed> out;
    if (!finished(run) || run.dir.empty()) return out;
    std::error_code ec;
    if (!fs::is_directory(run.dir, ec)) return out;
    const fs::path ckpt = fs::path(run.dir) / "checkpoint.bin";
    if (!keeps_checkpoint(keep, run) && fs::is_regular_file(ckpt, ec)) out.push_back({run.id, ckpt.string(), size_of(ckpt), true});
    for (fs::directory_iterator it(run.dir, ec), end; !ec && it != end; it.increment(ec)) {
        const fs::path p = it->path();
        if (p.extension() == ".tmp" && it->is_regular_file(ec)) out.push_back({run.id, p.string(), size_of(p), false});
    }
    return out;
}

std::vector<Reclaimed> reclaim(KeepCheckpoints keep, const RunRow& run, bool dry_run) {
    std::vector<Reclaimed> out = reclaimable(keep, run);
    if (dry_run) return out;
    std::vector<Reclaimed> freed;
    for (Reclaimed& r : out) {
        std::error_code ec;
        if (fs::remove(r.path, ec)) freed.push_back(std::move(r));
    }
    return freed;
}

std::uintmax_t GcReport::bytes() const {
    std::uintmax_t n = 0;
    for (const Reclaimed& r : freed) n += r.bytes;
    return n;
}

GcReport collect_garbage(Store& store, KeepCheckpoints keep, bool dry_run) {
    GcReport rep;
    for (RunStatus status : {RunStatus::Done, RunStatus::Failed}) {
        for (const RunRow& listed : store.runs_with_status(status)) {
            // Read again: a run a daemon started again since the list was read is not finished.
            const auto run = store.run(listed.id);
            if (!run || !finished(*run)) continue;
            ++rep.runs_seen;
            std::error_code ec;
            if (keeps_checkpoint(keep, *run) && fs::is_regular_file(fs::path(run->dir) / "checkpoint.bin", ec))
                ++rep.checkpoints_kept;
            for (Reclaimed& r : reclaim(keep, *run, dry_run)) rep.freed.push_back(std::move(r));
        }
    }
    return rep;
}

namespace {
// A scene file as the daemon writes it (the stored scene_json and a newline), without the newline.
std::string scene_text(const fs::path& p) {
    std::ifstream in(p);
    std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    while (!t.empty() && (t.back() == '\n' || t.back() == '\r')) t.pop_back();
    return t;
}
}  // namespace

std::vector<Adopted> adopt_checkpoints(Store& store, const std::string& from_runs_dir) {
    std::error_code ec;
    if (!fs::is_directory(from_runs_dir, ec))
        throw std::runtime_error("--checkpoints-from " + from_runs_dir + ": not a directory");
    std::map<std::string, fs::path> by_scene;  // the old directories holding a checkpoint
    for (const fs::directory_entry& e : fs::directory_iterator(from_runs_dir, ec)) {
        const fs::path ck = e.path() / "checkpoint.bin", sc = e.path() / "scene.json";
        if (fs::is_regular_file(ck, ec) && fs::is_regular_file(sc, ec)) by_scene.emplace(scene_text(sc), ck);
    }
    std::vector<Adopted> out;
    std::vector<RunRow> candidates = store.runs_with_status(RunStatus::Queued);
    for (RunRow& r : store.runs_with_status(RunStatus::Done))
        if (r.outcome == Outcome::Undecided) candidates.push_back(std::move(r));
    for (const RunRow& r : candidates) {
        const fs::path dest = fs::path(r.dir) / "checkpoint.bin";
        if (fs::exists(dest, ec)) continue;
        const auto hit = by_scene.find(r.scene_json);
        if (hit == by_scene.end()) continue;
        fs::create_directories(r.dir, ec);
        const fs::path tmp = fs::path(r.dir) / "checkpoint.bin.tmp";
        if (!fs::copy_file(hit->second, tmp, fs::copy_options::overwrite_existing, ec)) continue;
        fs::rename(tmp, dest, ec);
        if (ec) {
            fs::remove(tmp, ec);
            continue;
        }
        out.push_back({r.id, hit->second.string(), size_of(dest)});
    }
    return out;
}

}  // namespace wetsweep
