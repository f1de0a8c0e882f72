// `wetsweep judge`: recorded runs judged again by this binary's rules. Each result file (or each
// done run of a store whose series carries the criteria's columns) is replayed sample by sample
// through both rules, stopping where the run loop would have stopped, and printed beside the
// verdicts it was written with: one JSON object per line, so a changed rule can be checked on
// runs already made without running them again. Nothing is written anywhere.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/usage.hpp"
#include "orchestrator/measure/outcome.hpp"
#include "orchestrator/run/run_contract.hpp"
#include "orchestrator/spec/scene_json.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep::app {

namespace {
using nlohmann::json;

json verdict_json(const Verdict& v) { return {{"outcome", to_string(v.outcome)}, {"t_decided", v.t_decided}}; }

// One line: what the run was, what it was judged then, what the rules say now.
json line(const Scene& scene, const std::vector<Sample>& samples, const Verdict* then, const Verdict* then_rho,
          bool early_stop, double theta_safe) {
    CriterionParams params;
    params.early_stop = early_stop;
    if (theta_safe >= 0) params.theta_safe = params.ey_star.theta_safe = theta_safe;
    const Rejudgement now = judge_samples(scene, samples, params);
    json j = {{"L", scene.L}, {"h", scene.h}, {"E_cb", scene.E_cb}, {"s_cb", scene.s_cb}, {"F", scene.F},
              {"F_L", scene.F * scene.L}, {"t_end", samples.empty() ? 0.0 : samples.back().t}};
    json was = json::object();
    if (then) was["primary"] = verdict_json(*then);
    if (then_rho) was["second"] = verdict_json(*then_rho);
    j["stored"] = was;
    j["now"] = {{"primary", verdict_json(now.primary)},
                {"second", verdict_json(now.second)},
                {"second_reason", now.second.reason}};
    j["changed"] = {{"primary", then && then->outcome != now.primary.outcome},
                    {"second", then_rho && then_rho->outcome != now.second.outcome}};
    return j;
}
}  // namespace

int judge_command(int argc, char** argv) {
    std::vector<std::string> files;
    std::string db;
    double theta_safe = -1;  // < 0: the rules' own
    try {
        for (int a = 1; a < argc; ++a) {
            const std::string arg = argv[a];
            if (arg == "--db") {
                if (a + 1 >= argc) throw UsageError("--db needs a value");
                db = argv[++a];
            } else if (arg == "--theta-safe") {
                if (a + 1 >= argc) throw UsageError("--theta-safe needs a value");
                char* end = nullptr;
                theta_safe = std::strtod(argv[++a], &end);
                if (end == argv[a] || *end != '\0' || !(theta_safe >= 0) || !std::isfinite(theta_safe))
                    throw UsageError(std::string("--theta-safe must be a number >= 0, got '") + argv[a] + "'");
            } else if (!arg.empty() && arg[0] == '-') {
                throw UsageError("unknown option " + arg);
            } else {
                files.push_back(arg);
            }
        }
        if (files.empty() == db.empty()) throw UsageError("give either result files or --db PATH");
    } catch (const UsageError& e) {
        return usage_error("judge", e.what());
    }
    int failed = 0;
    for (const std::string& f : files) {
        try {
            const RecordedRun r = read_recorded_run(f);
            json j = line(r.scene, r.samples, r.judged ? &r.verdict : nullptr, r.has_rho ? &r.verdict_rho : nullptr,
                          r.early_stop, theta_safe);
            j["file"] = f;
            std::printf("%s\n", j.dump().c_str());
        } catch (const std::exception& e) {
            std::fprintf(stderr, "error: %s\n", e.what());
            ++failed;
        }
    }
    if (!db.empty()) {
        try {
            Store store(db, true);
            for (const RunRow& row : store.runs_with_status(RunStatus::Done)) {
                const std::optional<RunRow> full = store.run(row.id, true);
                try {
                    const SceneParse sp = parse_scene_text(full->scene_json);
                    if (!sp.errors.empty()) throw std::runtime_error("its scene is invalid: " + format_errors(sp.errors));
                    const std::vector<Sample> samples = samples_of_series(full->series_json);
                    Verdict then, then_rho;
                    if (full->outcome) then = {*full->outcome, full->t_decided, full->verdict};
                    if (full->outcome_rho) then_rho = {*full->outcome_rho, full->t_decided_rho, full->verdict_rho};
                    json j = line(sp.scene, samples, full->outcome ? &then : nullptr,
                                  full->outcome_rho ? &then_rho : nullptr, true, theta_safe);
                    j["run"] = row.id;
                    std::printf("%s\n", j.dump().c_str());
                } catch (const std::exception& e) {
                    std::fprintf(stderr, "error: run %lld: %s\n", static_cast<long long>(row.id), e.what());
                    ++failed;
                }
            }
        } catch (const std::exception& e) {
            std::fprintf(stderr, "error: %s\n", e.what());
            return 1;
        }
    }
    return failed > 0 ? 1 : 0;
}

}  // namespace wetsweep::app
