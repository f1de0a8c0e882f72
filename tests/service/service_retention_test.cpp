// Disk retention (orchestrator/daemon/retention.hpp) and `wetsweep gc`'s core: which files of
// which runs go under each policy; a running or queued run's files are never touched; a dry
// run changes nothing; the store (results, series) is never changed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include "orchestrator/run/run_key.hpp"
#include "orchestrator/daemon/retention.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {
namespace {

namespace fs = std::filesystem;

struct Fixture {
    fs::path dir;
    std::string db;
    std::int64_t decided = 0, undecided = 0, running = 0, failed = 0, queued = 0;
    Fixture() {
        static int n = 0;
        dir = fs::temp_directory_path() / ("wetsweep-retention-" + std::to_string(getpid()) + "-" + std::to_string(n++));
        fs::create_directories(dir);
        db = (dir / "db.sqlite").string();
        Store s(db);
        const char* text = R"({"name": "r", "grid": {"L": 6, "h": 2}, "protocol": {"seed": 5}})";
        const SpecParse sp = parse_spec_text(text);
        const std::int64_t study = s.insert_study(sp.spec, text);
        std::vector<RunRequest> req;
        for (int i = 0; i < 5; ++i) {
            RunRequest r;
            r.F = 1 + i;
            r.seed = 10 + i;
            r.scene_json = "{\"L\":6,\"h\":2,\"F\":" + std::to_string(r.F) + ",\"seed\":" + std::to_string(r.seed) + "}";
            r.run_key = run_key(r.scene_json, true, "test");
            req.push_back(r);
        }
        const auto ids = s.add_runs(s.points(study)[0].id, 1, req, "test");
        decided = ids[0], undecided = ids[1], running = ids[2], failed = ids[3], queued = ids[4];
        for (std::int64_t id : ids) {
            const std::string d = s.run(id)->dir;
            fs::create_directories(d);
            std::ofstream(d + "/checkpoint.bin") << std::string(1000, 'c');
            std::ofstream(d + "/checkpoint.bin.tmp") << std::string(300, 't');
            std::ofstream(d + "/result.json") << "{}";
            std::ofstream(d + "/stderr.log") << "log";
        }
        for (std::int64_t id : {decided, undecided, running, failed}) s.mark_run_started(id, "", "test");
        RunResult res;
        res.stop_reason = "decided";
        res.series_json = R"({"t":[0,1]})";
        res.outcome = Outcome::Flowing;
        s.mark_run_done(decided, res);
        res.outcome = Outcome::Undecided;
        res.stop_reason = "t_max";
        s.mark_run_done(undecided, res);
        s.mark_run_failed(failed, 1, "engine error");
    }
    ~Fixture() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    std::string file(std::int64_t run, const char* name) {
        Store s(db, true);
        return s.run(run)->dir + "/" + name;
    }
    bool has(std::int64_t run, const char* name) { return fs::exists(file(run, name)); }
};

TEST(Retention, PoliciesParseAndNameThemselves) {
    KeepCheckpoints k = KeepCheckpoints::All;
    for (const char* name : {"undecided", "all", "none"}) {
        ASSERT_TRUE(parse_keep_checkpoints(name, k)) << name;
        EXPECT_STREQ(to_string(k), name);
    }
    EXPECT_FALSE(parse_keep_checkpoints("some", k));
    EXPECT_FALSE(parse_keep_checkpoints("", k));
}

TEST(Retention, GcByDefaultKeepsOnlyTheCheckpointsOfUndecidedRuns) {
    Fixture f;
    Store s(f.db, true);
    const GcReport rep = collect_garbage(s, KeepCheckpoints::Undecided, false);
    EXPECT_EQ(rep.runs_seen, 3);  // decided, undecided, failed
    EXPECT_EQ(rep.checkpoints_kept, 1);
    // Freed: the checkpoints of the decided and failed runs (1000 bytes each) and the .tmp
    // leftovers of the three finished runs (300 bytes each).
    EXPECT_EQ(rep.freed.size(), 5u);
    EXPECT_EQ(rep.bytes(), 2 * 1000u + 3 * 300u);
    EXPECT_FALSE(f.has(f.decided, "checkpoint.bin"));
    EXPECT_FALSE(f.has(f.failed, "checkpoint.bin"));
    EXPECT_TRUE(f.has(f.undecided, "checkpoint.bin")) << "an undecided run may be continued";
    for (std::int64_t id : {f.decided, f.undecided, f.failed}) {
        EXPECT_FALSE(f.has(id, "checkpoint.bin.tmp"));
        EXPECT_TRUE(f.has(id, "result.json"));
        EXPECT_TRUE(f.has(id, "stderr.log"));
    }
    // A running run (writing its checkpoint) and a queued one (to resume from it): untouched.
    for (std::int64_t id : {f.running, f.queued}) {
        EXPECT_TRUE(f.has(id, "checkpoint.bin")) << "run " << id;
        EXPECT_TRUE(f.has(id, "checkpoint.bin.tmp")) << "run " << id;
    }
    // The store is unchanged: results and series stay.
    EXPECT_EQ(s.run(f.decided, true)->series_json, R"({"t":[0,1]})");
    EXPECT_EQ(s.run(f.decided)->outcome, Outcome::Flowing);
    // Again: nothing left to free.
    EXPECT_EQ(collect_garbage(s, KeepCheckpoints::Undecided, false).freed.size(), 0u);
}

TEST(Retention, NoneAndAll) {
    {
        Fixture f;
        Store s(f.db, true);
        const GcReport rep = collect_garbage(s, KeepCheckpoints::None, false);
        EXPECT_EQ(rep.checkpoints_kept, 0);
        EXPECT_EQ(rep.bytes(), 3 * 1000u + 3 * 300u);
        EXPECT_FALSE(f.has(f.undecided, "checkpoint.bin"));
        EXPECT_TRUE(f.has(f.running, "checkpoint.bin"));
        EXPECT_TRUE(f.has(f.queued, "checkpoint.bin"));
    }
    {
        Fixture f;
        Store s(f.db, true);
        const GcReport rep = collect_garbage(s, KeepCheckpoints::All, false);
        EXPECT_EQ(rep.checkpoints_kept, 3);
        EXPECT_EQ(rep.bytes(), 3 * 300u) << "only the temporary leftovers go";
        for (std::int64_t id : {f.decided, f.undecided, f.failed}) EXPECT_TRUE(f.has(id, "checkpoint.bin"));
    }
}

TEST(Retention, ADryRunSaysWhatWouldGoAndChangesNothing) {
    Fixture f;
    Store s(f.db, true);
    const GcReport dry = collect_garbage(s, KeepCheckpoints::None, true);
    EXPECT_EQ(dry.bytes(), 3 * 1000u + 3 * 300u);
    for (std::int64_t id : {f.decided, f.undecided, f.running, f.failed, f.queued}) {
        EXPECT_TRUE(f.has(id, "checkpoint.bin")) << "run " << id;
        EXPECT_TRUE(f.has(id, "checkpoint.bin.tmp")) << "run " << id;
    }
    // What the real one then frees is what the dry run announced.
    const GcReport real = collect_garbage(s, KeepCheckpoints::None, false);
    ASSERT_EQ(real.freed.size(), dry.freed.size());
    for (std::size_t i = 0; i < real.freed.size(); ++i) EXPECT_EQ(real.freed[i].path, dry.freed[i].path);
}


// A store moved by an archive (which carries no checkpoint) takes the checkpoints of its queued
// and undecided runs from the old run directories, matched by scene: those runs then resume
// instead of starting again from t = 0. Decided, failed and running runs take none, a run that
// has one keeps it, and a directory of another scene gives nothing.
TEST(Retention, AMovedStoreTakesTheCheckpointsOfItsQueuedAndUndecidedRunsFromTheOldDirectories) {
    Fixture f;
    const fs::path old = f.dir / "old.runs";
    Store s(f.db);
    std::map<std::int64_t, std::string> scene;
    for (std::int64_t id : {f.decided, f.undecided, f.running, f.failed, f.queued}) {
        const RunRow r = *s.run(id);
        scene[id] = r.scene_json;
        fs::remove(r.dir + "/checkpoint.bin");
        const fs::path d = old / ("r" + std::to_string(id));
        fs::create_directories(d);
        std::ofstream(d / "scene.json") << r.scene_json << "\n";  // as the daemon writes it
        std::ofstream(d / "checkpoint.bin") << std::string(500 + id, 'o');
    }
    // Another scene's directory, and one without a checkpoint.
    fs::create_directories(old / "r999");
    std::ofstream(old / "r999" / "scene.json") << R"({"L":6,"h":2,"F":9,"seed":99})" << "\n";
    std::ofstream(old / "r999" / "checkpoint.bin") << "x";
    fs::create_directories(old / "r998");
    std::ofstream(old / "r998" / "scene.json") << scene[f.queued] << "\n";
    // The undecided run already has one of its own: kept.
    std::ofstream(f.file(f.undecided, "checkpoint.bin")) << "mine";
    const std::vector<Adopted> got = adopt_checkpoints(s, old.string());
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].run_id, f.queued);
    EXPECT_EQ(got[0].bytes, 500u + f.queued);
    std::ifstream in(f.file(f.queued, "checkpoint.bin"));
    const std::string copied((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(copied, std::string(500 + f.queued, 'o'));
    EXPECT_FALSE(f.has(f.queued, "checkpoint.bin.tmp"));
    for (std::int64_t id : {f.decided, f.running, f.failed}) EXPECT_FALSE(f.has(id, "checkpoint.bin")) << id;
    std::ifstream mine(f.file(f.undecided, "checkpoint.bin"));
    EXPECT_EQ(std::string((std::istreambuf_iterator<char>(mine)), std::istreambuf_iterator<char>()), "mine");
    // Without its own, the undecided run takes the old one too; a second pass copies nothing new.
    fs::remove(f.file(f.undecided, "checkpoint.bin"));
    EXPECT_EQ(adopt_checkpoints(s, old.string()).size(), 1u);
    EXPECT_TRUE(f.has(f.undecided, "checkpoint.bin"));
    EXPECT_TRUE(adopt_checkpoints(s, old.string()).empty());
    EXPECT_THROW(adopt_checkpoints(s, (f.dir / "nowhere").string()), std::runtime_error);
}

}  // namespace
}  // namespace wetsweep
