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

}  // namespace
}  // namespace wetsweep
