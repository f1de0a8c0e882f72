// libFuzzer target: study spec text -> parse_spec_text. Besides the sanitizers' checks (no
// crash, no leak, no undefined behaviour on any input), it checks what a parse promises:
// errors name a field and give a reason, in valid UTF-8; a spec without errors has valid, distinct points
// within the limit, F = 0, each seeded by point_seed; the same text parses the same twice.
// Built and run by tests/fuzz/run_spec_fuzz.sh.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>
#include <tuple>

#include <nlohmann/json.hpp>

#include "orchestrator/spec/spec.hpp"

using namespace wetsweep;

namespace {
void check(bool ok, const char* what) {
    if (!ok) {
        std::fprintf(stderr, "spec_fuzz: invariant violated: %s\n", what);
        std::abort();
    }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    SpecLimits limits;
    limits.max_points = 200;  // keeps each input cheap; the logic is the same at 1000
    const SpecParse p = parse_spec_text(text, limits);
    if (!p.errors.empty()) {
        check(p.spec.points.empty(), "a spec with errors has no points");
        // at most max_errors from the spec (plus one line counting the rest) and max_errors duplicate keys
        check(p.errors.size() <= 2 * limits.max_errors + 1, "error list bounded");
        for (const FieldError& e : p.errors) {
            check(!e.field.empty(), "every error names a field");
            check(!e.reason.empty(), "every error gives a reason");
            // valid UTF-8: the API can send every error as JSON (dump throws otherwise)
            try {
                (void)nlohmann::json({e.field, e.reason}).dump();
            } catch (const nlohmann::json::exception&) {
                check(false, "errors are valid UTF-8");
            }
        }
        return 0;
    }
    check(!p.spec.points.empty(), "a good spec has points");
    check(p.spec.points.size() <= limits.max_points, "points within the limit");
    check(!p.spec.name.empty() && p.spec.name.size() <= 100, "name length");
    check(p.spec.priority >= 1 && p.spec.priority <= 100, "priority range");
    std::set<std::tuple<double, double, double, double>> seen;
    for (const PointSpec& pt : p.spec.points) {
        const Scene& s = pt.scene;
        check(s.F == 0.0, "F = 0");
        check(s.N > 0 && s.H >= 2.0, "scene completed");
        check(s.seed == point_seed(p.spec.seed, s.L, s.h, s.E_cb, s.s_cb), "point seed");
        check(seen.emplace(s.L, s.h, s.E_cb, s.s_cb).second, "points distinct");
        check(pt.batch >= 1 && pt.batch <= 16, "batch range");
        check(std::isfinite(pt.settings.F_guess) && pt.settings.F_guess > 0, "F_guess finite > 0");
        check(pt.settings.max_runs >= 1, "max_runs >= 1");
        Scene again = s;
        again.N = 0;  // validate from h, as the spec did
        check(complete_and_validate(again).empty(), "scene valid");
        check(again.N == s.N, "same N");
    }
    const SpecParse q = parse_spec_text(text, limits);
    check(q.errors.empty() && q.spec.points.size() == p.spec.points.size(), "deterministic");
    for (std::size_t i = 0; i < q.spec.points.size(); ++i)
        check(q.spec.points[i].scene.seed == p.spec.points[i].scene.seed, "deterministic seeds");
    return 0;
}
