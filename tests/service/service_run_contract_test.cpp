// The run contract: its command line parses back to what built it; a run stopped at a short
// horizon and continued from its checkpoint to a longer one ends exactly as a run made to the
// longer horizon at once; result.json is versioned, today's and wetsweep 0.1's files are read,
// a file of an unknown version is refused by name.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "orchestrator/measure/outcome.hpp"
#include "orchestrator/run/run_contract.hpp"

namespace wetsweep {
namespace {

using nlohmann::json;

class RunContract : public ::testing::Test {
protected:
    void SetUp() override {
        char tmpl[] = "/tmp/wetsweep-run-contract.XXXXXX";
        ASSERT_NE(mkdtemp(tmpl), nullptr);
        dir_ = tmpl;
    }
    void TearDown() override { std::filesystem::remove_all(dir_); }
    std::string path(const std::string& name) const { return dir_ + "/" + name; }
    void spit(const std::string& name, const std::string& text) const { std::ofstream(path(name)) << text; }
    json slurp_json(const std::string& name) const { return json::parse(std::ifstream(path(name))); }
    std::string dir_;
};

bool same(const RunInput& a, const RunInput& b) {
    return a.scene_path == b.scene_path && a.out_path == b.out_path && a.checkpoint_path == b.checkpoint_path &&
           a.checkpoint_every_s == b.checkpoint_every_s && a.resume_path == b.resume_path && a.t_max == b.t_max &&
           a.judge == b.judge && a.criterion.early_stop == b.criterion.early_stop && a.check_every == b.check_every;
}

TEST(RunArguments, ParseBackToTheInputThatBuiltThem) {
    RunInput in;
    in.scene_path = "s c.json";
    in.out_path = "r.json";
    in.checkpoint_path = "ck.bin";
    in.checkpoint_every_s = 0.05;
    in.resume_path = "ck.bin";
    in.t_max = 1600;
    in.judge = true;
    in.criterion.early_stop = false;
    in.check_every = 1000;
    EXPECT_TRUE(same(parse_run_arguments(run_arguments(in)), in));
    RunInput plain;
    plain.scene_path = "a.json";
    plain.out_path = "b.json";
    EXPECT_TRUE(same(parse_run_arguments(run_arguments(plain)), plain));
}

TEST(RunArguments, AJobsCommandLineCarriesResumeAndContinuation) {
    const auto argv = job_command_line("/bin/ws", job_run_input(true, 400, 30, true));
    const std::vector<std::string> expect = {"/bin/ws",        "run",   "scene.json",         "--out",
                                             "result.json",    "--judge", "--checkpoint",     "checkpoint.bin",
                                             "--checkpoint-every", "30",  "--resume",         "checkpoint.bin",
                                             "--t-max",        "400"};
    EXPECT_EQ(argv, expect);
    const auto fresh = job_command_line("/bin/ws", job_run_input(false, 0, 30, true));
    EXPECT_EQ(std::find(fresh.begin(), fresh.end(), "--resume"), fresh.end());
    EXPECT_EQ(std::find(fresh.begin(), fresh.end(), "--t-max"), fresh.end());
    EXPECT_EQ(std::find(fresh.begin(), fresh.end(), "--no-early-stop"), fresh.end());
    // A point with early_stop false: its jobs are judged but run to t_max.
    const auto late = job_command_line("/bin/ws", job_run_input(false, 0, 30, false));
    EXPECT_NE(std::find(late.begin(), late.end(), "--judge"), late.end());
    EXPECT_NE(std::find(late.begin(), late.end(), "--no-early-stop"), late.end());
}

TEST(RunArguments, BadArgumentsAreNamed) {
    auto error_of = [](const std::vector<std::string>& a) {
        try {
            parse_run_arguments(a);
        } catch (const RunInputError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(error_of({"s.json"}).find("--out RESULT.json is required"), std::string::npos);
    EXPECT_NE(error_of({"--out", "r"}).find("no SCENE.json given"), std::string::npos);
    EXPECT_NE(error_of({"s.json", "--out"}).find("--out needs a value"), std::string::npos);
    EXPECT_NE(error_of({"s.json", "--out", "r", "--colour"}).find("unknown option --colour"), std::string::npos);
    EXPECT_NE(error_of({"s.json", "--out", "r", "--t-max", "0"}).find("--t-max must be > 0"), std::string::npos);
    EXPECT_NE(error_of({"s.json", "--out", "r", "--t-max", "4x"}).find("--t-max needs a number"), std::string::npos);
    EXPECT_NE(error_of({"s.json", "--out", "r", "--check-every", "-1"}).find("--check-every"), std::string::npos);
    EXPECT_NE(error_of({"s.json", "t.json", "--out", "r"}).find("unexpected argument t.json"), std::string::npos);
}

TEST_F(RunContract, AContinuedRunEndsAsARunMadeToTheLongerHorizonAtOnce) {
    spit("scene.json", R"({"L": 6, "h": 2, "F": 1.2, "t_max": 6, "seed": 4})");
    RunInput first;
    first.scene_path = path("scene.json");
    first.out_path = path("first.json");
    first.checkpoint_path = path("ck.bin");
    first.judge = true;
    run_to_result(first);
    const json a = slurp_json("first.json");
    ASSERT_EQ(a["t_end"], 6.0);
    ASSERT_EQ(a["stop_reason"], "t_max");

    RunInput more = first;  // the same scene file, resumed to t = 14
    more.out_path = path("continued.json");
    more.resume_path = path("ck.bin");
    more.t_max = 14;
    run_to_result(more);
    RunInput straight = first;
    straight.out_path = path("straight.json");
    straight.checkpoint_path = "";
    straight.t_max = 14;
    run_to_result(straight);

    json c = slurp_json("continued.json"), s = slurp_json("straight.json");
    EXPECT_EQ(c["perf"]["resumed_from_t"], 6.0);
    EXPECT_FALSE(s["perf"].contains("resumed_from_t"));
    EXPECT_EQ(c["scene"]["t_max"], 14.0);
    EXPECT_EQ(c["run"]["t_max"], 14.0);
    c.erase("perf");
    s.erase("perf");
    EXPECT_EQ(c, s);  // series, ledger, counters, verdict: everything but the attempt's perf
    EXPECT_EQ(c["series"]["t"].size(), a["series"]["t"].size() + 16);  // 8 more time units at dt 0.5
}

TEST_F(RunContract, AContinuationOfAnotherScenesCheckpointIsRefused) {
    spit("scene.json", R"({"L": 6, "h": 2, "F": 1.2, "t_max": 2, "seed": 4})");
    spit("other.json", R"({"L": 6, "h": 2, "F": 1.3, "t_max": 2, "seed": 4})");
    RunInput in;
    in.scene_path = path("scene.json");
    in.out_path = path("r.json");
    in.checkpoint_path = path("ck.bin");
    run_to_result(in);
    in.scene_path = path("other.json");
    in.out_path = path("o.json");
    in.resume_path = path("ck.bin");
    in.t_max = 4;
    EXPECT_THROW(run_to_result(in), RunInputError);
    struct stat st {};
    EXPECT_NE(::stat(path("o.json").c_str(), &st), 0);
}

TEST_F(RunContract, TheResultOfAJudgedRunIsReadBack) {
    spit("scene.json", R"({"L": 6, "h": 2, "F": 1.2, "t_max": 3, "seed": 4})");
    RunInput in = job_run_input(false, 0, 30, true);  // a job's input, in the test's directory
    for (std::string* p : {&in.scene_path, &in.out_path, &in.checkpoint_path}) *p = path(*p);
    run_to_result(in);
    const json j = slurp_json("result.json");
    EXPECT_EQ(j["format_version"], kResultFormatVersion);
    const RunResult r = read_run_result(dir_);
    EXPECT_EQ(r.outcome, j["verdict"]["outcome"]);
    EXPECT_EQ(r.t_end, 3.0);
    EXPECT_EQ(r.events, j["counters"]["physical_events"].get<std::uint64_t>());
    EXPECT_EQ(json::parse(r.series_json)["t"], j["series"]["t"]);
    EXPECT_EQ(read_result_cpu_s(path("result.json")), j["perf"]["cpu_s"].get<double>());
}

// A result.json as wetsweep 0.1 wrote it (no format_version), cut to the fields it read.
json version1_result() {
    return json::parse(R"({
      "engine_version": "0.1.0", "scene": {"L": 6}, "t_end": 40, "stop_reason": "decided",
      "series": {"t": [0, 0.5], "E_x": [1, 2], "E_y": [3, 4], "E_z": [5, 6], "bridges": [0, 7]},
      "ledger": {"drift": 0}, "counters": {"physical_events": 1234},
      "profiles": {"C_f": 0.5, "x": [1], "v_y": [2]}, "floor_force": {"mean": 1},
      "verdict": {"outcome": "arrested", "t_decided": 39.5, "reason": "cold"},
      "perf": {"wall_s": 2, "cpu_s": 1.5}})");
}

TEST_F(RunContract, Version1ResultsAreRead) {
    std::ofstream(path("result.json")) << version1_result().dump();
    const RunResult r = read_run_result(dir_);
    EXPECT_EQ(r.outcome, Outcome::Arrested);
    EXPECT_EQ(r.verdict, "cold");
    EXPECT_EQ(r.t_decided, 39.5);
    EXPECT_EQ(r.t_end, 40);
    EXPECT_EQ(r.events, 1234u);
    EXPECT_EQ(r.cpu_s, 1.5);
    EXPECT_EQ(json::parse(r.summary_json)["last_sample"]["bridges"], 7);
}

TEST_F(RunContract, AResultOfAnUnknownVersionIsRefusedByName) {
    for (const json& v : {json(kResultFormatVersion + 1), json(0), json("2"), json(1.5)}) {
        json j = version1_result();
        j["format_version"] = v;
        std::ofstream(path("result.json")) << j.dump();
        try {
            read_run_result(dir_);
            ADD_FAILURE() << "format_version " << v.dump() << " was read";
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find("format_version " + v.dump()), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("reads versions 1 to"), std::string::npos) << e.what();
        }
    }
    json j = version1_result();
    j.erase("verdict");
    std::ofstream(path("result.json")) << j.dump();
    EXPECT_THROW(read_run_result(dir_), std::runtime_error);
}


// A stored run judged again (`wetsweep judge`): the series kept with the run in the store has
// every column the criteria read, and replaying it gives the verdicts the live run was written
// with, at the same times.
TEST_F(RunContract, AStoredSeriesIsJudgedAgainToTheVerdictsOfTheLiveRun) {
    spit("scene.json", R"({"L": 6, "h": 2, "F": 0.3, "t_max": 80, "seed": 4})");
    RunInput in = job_run_input(false, 0, 30, true);
    for (std::string* p : {&in.scene_path, &in.out_path, &in.checkpoint_path}) *p = path(*p);
    run_to_result(in);
    const RunResult r = read_run_result(dir_);
    ASSERT_EQ(r.outcome, Outcome::Arrested) << r.verdict;  // far below F_ex L ~ 12 at L = 6
    const RecordedRun rec = read_recorded_run(path("result.json"));
    const std::vector<Sample> stored = samples_of_series(r.series_json);
    ASSERT_EQ(stored.size(), rec.samples.size());
    for (const std::vector<Sample>* ss : {&stored, &rec.samples}) {
        const Rejudgement again = judge_samples(rec.scene, *ss);
        EXPECT_EQ(again.primary.outcome, r.outcome);
        EXPECT_EQ(again.primary.t_decided, r.t_decided);
        EXPECT_EQ(again.primary.reason, r.verdict);
        ASSERT_TRUE(r.outcome_rho.has_value());
        EXPECT_EQ(again.second.outcome, *r.outcome_rho);
        EXPECT_EQ(again.second.t_decided, r.t_decided_rho);
        EXPECT_EQ(again.t_stop, r.t_end);
    }
    json j = slurp_json("result.json");
    j["series"].erase("work");
    std::ofstream(path("no_work.json")) << j.dump();
    try {
        read_recorded_run(path("no_work.json"));
        ADD_FAILURE() << "a series without work was read";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("no column work"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("no_work.json"), std::string::npos) << e.what();
    }
}

// Two runs of section (a) at L = 50 from the daemon's run directories (tests/service/recorded_runs,
// cut to the columns the criteria read; the note in each file says which run). The second
// opinion written with them is the rho rule before its unfed test.
std::string recorded(const std::string& name) {
    return std::string(WETSWEEP_SOURCE_DIR) + "/tests/service/recorded_runs/" + name + ".json";
}

// The forcing's centre-of-mass-frame work over [t0, t1] per particle in E_cb, against the
// rattling energy 3 (E_x + E_z) / (2N) at t1: computed here from the series alone.
double work_over_rattling(const RecordedRun& r, double t0, double t1) {
    const Sample *a = nullptr, *b = nullptr;
    for (const Sample& s : r.samples) {
        if (!a && s.t >= t0) a = &s;
        if (s.t <= t1) b = &s;
    }
    const double n = r.scene.N, slide_a = a->P_y * a->P_y / (2 * n), slide_b = b->P_y * b->P_y / (2 * n);
    const double work = (b->work - slide_b) - (a->work - slide_a);
    return work / (1.5 * (b->E_x + b->E_z));  // 3 (E_x + E_z) / (2N) per particle, times N
}

TEST(RecordedRuns, AnL50PlugFlowIsNoLongerCalledArrestedByTheSecondOpinion) {
    const RecordedRun r = read_recorded_run(recorded("L50_plug_flow"));
    ASSERT_EQ(r.scene.L, 50);
    // As written: the primary undecided at t = 600 (the bed never settled), the rho rule
    // arrested at t = 29.5, just after the hot start.
    ASSERT_EQ(r.verdict.outcome, Outcome::Undecided);
    ASSERT_EQ(r.verdict_rho.outcome, Outcome::Arrested);
    ASSERT_EQ(r.verdict_rho.t_decided, 29.5);
    // What the rho rule missed: over the window it called (t = 13.5 to 29.5) the forcing did
    // about ten times the rattling energy's worth of work: the bed was being sheared.
    EXPECT_GT(work_over_rattling(r, 13.5, 29.5), 5.0);
    const Rejudgement now = judge_samples(r.scene, r.samples);
    EXPECT_EQ(now.primary.outcome, Outcome::Undecided) << now.primary.reason;
    EXPECT_NE(now.second.outcome, Outcome::Arrested) << now.second.reason;
    EXPECT_LT(now.t_stop, 0);
}

TEST(RecordedRuns, AnL50ArrestedBedIsStillCalledArrestedByBoth) {
    const RecordedRun r = read_recorded_run(recorded("L50_arrested"));
    ASSERT_EQ(r.verdict.outcome, Outcome::Arrested);
    // Settled: the work over the last 16 time units is below the rattling energy.
    EXPECT_LT(work_over_rattling(r, r.samples.back().t - 16, r.samples.back().t), 1.0);
    const Rejudgement now = judge_samples(r.scene, r.samples);
    EXPECT_EQ(now.primary.outcome, Outcome::Arrested) << now.primary.reason;
    EXPECT_EQ(now.primary.t_decided, r.verdict.t_decided);
    EXPECT_EQ(now.second.outcome, Outcome::Arrested) << now.second.reason;
    EXPECT_LE(now.second.t_decided, now.primary.t_decided);
    EXPECT_NE(now.second.reason.find("unfed"), std::string::npos) << now.second.reason;
}

}  // namespace
}  // namespace wetsweep
