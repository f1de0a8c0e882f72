#include "orchestrator/judged_run.hpp"

#include <time.h>

#include <chrono>

#include "engine/init.hpp"

namespace wetsweep {

namespace {
double thread_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

JudgedRun run_judged(const Scene& scene, const CriterionParams& criterion) {
    const double cpu0 = thread_cpu_seconds();
    const auto wall0 = std::chrono::steady_clock::now();
    const InitialState st = initial_state(scene);
    Engine engine(config_for(scene), st.pos, st.vel);
    ArrestCriterion judge(scene, criterion);
    const Engine::Stop stop =
        engine.run(scene.t_max, [&](const Engine& e) { return judge.observe(e.series().back()); });
    JudgedRun r;
    r.t_end = engine.time();
    r.verdict = stop == Engine::Stop::Requested ? judge.verdict() : judge.finish(engine.time());
    r.second_verdict = judge.second_opinion(engine.time());
    r.stop_reason = stop == Engine::Stop::Requested ? "decided" : "t_max";
    r.events = engine.counters().physical();
    r.cpu_s = thread_cpu_seconds() - cpu0;
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    return r;
}

}  // namespace wetsweep
