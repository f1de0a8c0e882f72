// Study specs: JSON -> StudySpec, every error naming its field. The format is documented in
// studies/SPEC.md (for the user) and studies/study.schema.json (for tools); the rules that a
// schema cannot say (a point's scene must be valid, links, limits) are checked here.
#include "orchestrator/spec/spec.hpp"

#include "orchestrator/spec/scene_json.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

namespace wetsweep {

using nlohmann::json;

namespace {

// ---- formatting ----------------------------------------------------------------------------

// Shortest decimal that reads back as x (locale-independent).
std::string num(double x) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, x);
    return std::string(buf, r.ptr);
}

// x rounded to 12 significant digits: range and linked values are computed, and rounding
// makes them the doubles of their decimals (0.3, not 0.30000000000000004) on every platform,
// so that a typed 0.3 elsewhere is the same point (and gets the same seed).
double round12(double x) {
    if (!std::isfinite(x)) return x;
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 12);
    double y = x;
    std::from_chars(buf, r.ptr, y);
    return y;
}

// A value for a message, never the dump of a whole (possibly huge or deep) object or list.
std::string describe(const json& v) {
    switch (v.type()) {
        case json::value_t::object: return "an object";
        case json::value_t::array: return "a list";
        case json::value_t::null: return "null";
        case json::value_t::boolean: return v.get<bool>() ? "true" : "false";
        case json::value_t::string: {
            std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
            if (s.size() > 42) s = s.substr(0, 38) + "...\"";
            return "the string " + s;
        }
        case json::value_t::number_integer:
        case json::value_t::number_unsigned:
        case json::value_t::number_float: return v.dump();
        default: return "an unsupported value";
    }
}

// ---- errors --------------------------------------------------------------------------------

// The path of `key` in the object at `prefix` ("" for the top level): prefix.key for a plain
// key, prefix["odd key"] (quoted, cut at 40 bytes) for an empty or unusual one, so that every
// error names a field that can be found in the text.
std::string key_path(const std::string& prefix, const std::string& key) {
    bool plain = !key.empty() && key.size() <= 40;
    for (unsigned char c : key) plain = plain && c < 128 && (std::isalnum(c) || c == '_');
    if (plain) return prefix.empty() ? key : prefix + "." + key;
    std::string q = json(key.size() > 40 ? key.substr(0, 40) : key).dump(-1, ' ', false, json::error_handler_t::replace);
    if (key.size() > 40) q.insert(q.size() - 1, "...");
    return (prefix.empty() ? "(spec)" : prefix) + "[" + q + "]";
}

class Errors {
public:
    explicit Errors(std::size_t cap) : cap_(cap) {}
    void add(std::string field, std::string reason) {
        ++total_;
        if (list_.size() < cap_) list_.push_back({std::move(field), std::move(reason)});
    }
    std::size_t total() const { return total_; }
    std::vector<FieldError> finish() {
        if (total_ > list_.size())
            list_.push_back({"(spec)", std::to_string(total_ - list_.size()) + " more errors not listed"});
        return std::move(list_);
    }

private:
    std::size_t cap_;
    std::size_t total_ = 0;
    std::vector<FieldError> list_;
};

// ---- typed values --------------------------------------------------------------------------

// A number in (lo, hi], or [lo, hi] when lo_closed.
bool read_number(const json& v, const std::string& path, double lo, bool lo_closed, double hi, double& out,
                 Errors& e) {
    const std::string range = std::string(lo_closed ? "[" : "(") + num(lo) + ", " + num(hi) + "]";
    if (!v.is_number()) {
        e.add(path, "must be a number in " + range + ", got " + describe(v));
        return false;
    }
    const double x = v.get<double>();
    if (!std::isfinite(x) || (lo_closed ? x < lo : x <= lo) || x > hi) {
        e.add(path, "must be a number in " + range + ", got " + describe(v));
        return false;
    }
    out = x;
    return true;
}

// An integer in [lo, hi] (hi >= 0), written as one (no decimal point, no exponent).
bool read_int(const json& v, const std::string& path, long long lo, long long hi, long long& out, Errors& e) {
    bool ok = false;
    if (v.is_number_unsigned()) {
        const std::uint64_t u = v.get<std::uint64_t>();
        if (u <= static_cast<std::uint64_t>(hi) && static_cast<long long>(u) >= lo) {
            out = static_cast<long long>(u);
            ok = true;
        }
    } else if (v.is_number_integer()) {
        const long long i = v.get<std::int64_t>();
        if (i >= lo && i <= hi) {
            out = i;
            ok = true;
        }
    }
    if (!ok)
        e.add(path, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                        describe(v) + (v.is_number_float() ? " (write integers without a decimal point or exponent)" : ""));
    return ok;
}

bool read_seed(const json& v, const std::string& path, std::uint64_t& out, Errors& e) {
    if (v.is_number_unsigned()) {
        out = v.get<std::uint64_t>();
        return true;
    }
    if (v.is_number_integer() && v.get<std::int64_t>() >= 0) {
        out = static_cast<std::uint64_t>(v.get<std::int64_t>());
        return true;
    }
    e.add(path, "must be an integer in [0, 18446744073709551615], got " + describe(v) +
                    (v.is_number_float() ? " (write integers without a decimal point or exponent)" : ""));
    return false;
}

bool read_bool(const json& v, const std::string& path, bool& out, Errors& e) {
    if (!v.is_boolean()) {
        e.add(path, "must be true or false, got " + describe(v));
        return false;
    }
    out = v.get<bool>();
    return true;
}

bool require_object(const json& v, const std::string& path, Errors& e) {
    if (v.is_object()) return true;
    e.add(path, "must be an object, got " + describe(v));
    return false;
}

// ---- the four parameters of a point ---------------------------------------------------------

constexpr int kAxes = 4;
constexpr const char* kAxisName[kAxes] = {"L", "h", "E_cb", "s_cb"};
// Upper bounds: far beyond any run the engine can do (2e7 particles), low enough that no
// product in the scene's validation overflows. s_cb <= 0.5 is the model's own limit.
constexpr double kAxisMax[kAxes] = {1e4, 1e4, 1e6, 0.5};
constexpr long long kMaxSteps = 1'000'000;
constexpr std::size_t kMaxPointsListed = 20;  // points whose validation errors are listed

int axis_index(const std::string& k) {
    for (int a = 0; a < kAxes; ++a)
        if (k == kAxisName[a]) return a;
    return -1;
}

using Values = std::array<double, kAxes>;

std::string label(const Values& v) {
    return "L=" + num(v[0]) + ", h=" + num(v[1]) + ", E_cb=" + num(v[2]) + ", s_cb=" + num(v[3]);
}

std::string unknown_key_reason(const std::string& k, const char* where) {
    if (k == "F") return "not allowed: the estimator chooses the amplitudes";
    return std::string("unknown key") + where;
}

// One axis of a grid: a value, a list, or a range.
struct Axis {
    bool given = false;
    bool ok = false;
    bool range = false;
    double from = 0, to = 0;
    long long steps = 0;
    bool log = false;
    std::vector<double> values;  // a value or a list; a range's after expand()
    std::uint64_t count() const { return range ? static_cast<std::uint64_t>(steps) : values.size(); }
    void expand() {
        if (!range) return;
        values.clear();
        values.reserve(static_cast<std::size_t>(steps));
        const double n1 = static_cast<double>(steps - 1);
        for (long long i = 0; i < steps; ++i) {
            double x;
            if (i == 0) x = from;
            else if (i == steps - 1) x = to;
            else if (!log) x = round12((from * static_cast<double>(steps - 1 - i) + to * static_cast<double>(i)) / n1);
            else x = round12(std::exp((std::log(from) * static_cast<double>(steps - 1 - i) + std::log(to) * static_cast<double>(i)) / n1));
            values.push_back(x);
        }
    }
};

void parse_axis(const json& v, const std::string& path, int a, Axis& ax, Errors& e) {
    ax.given = true;
    const std::size_t before = e.total();
    const double hi = kAxisMax[a];
    if (v.is_number()) {
        double x = 0;
        if (read_number(v, path, 0, false, hi, x, e)) ax.values.push_back(x);
    } else if (v.is_array()) {
        if (v.empty()) e.add(path, "must not be an empty list");
        for (std::size_t i = 0; i < v.size(); ++i) {
            double x = 0;
            if (read_number(v[i], path + "[" + std::to_string(i) + "]", 0, false, hi, x, e)) ax.values.push_back(x);
        }
    } else if (v.is_object()) {
        ax.range = true;
        bool has_from = false, has_to = false, has_steps = false;
        bool from_ok = false, to_ok = false, steps_ok = false;
        for (auto it = v.begin(); it != v.end(); ++it) {
            const std::string& k = it.key();
            const std::string p = key_path(path, k);
            if (k == "from") { has_from = true; from_ok = read_number(*it, p, 0, false, hi, ax.from, e); }
            else if (k == "to") { has_to = true; to_ok = read_number(*it, p, 0, false, hi, ax.to, e); }
            else if (k == "steps") { has_steps = true; steps_ok = read_int(*it, p, 1, kMaxSteps, ax.steps, e); }
            else if (k == "scale") {
                if (*it == "linear") ax.log = false;
                else if (*it == "log") ax.log = true;
                else e.add(p, "must be \"linear\" or \"log\", got " + describe(*it));
            } else e.add(p, "unknown key (a range has from, to, steps and scale)");
        }
        if (!has_from) e.add(path + ".from", "is required in a range");
        if (!has_to) e.add(path + ".to", "is required in a range");
        if (!has_steps) e.add(path + ".steps", "is required in a range");
        if (from_ok && to_ok && steps_ok) {
            if (ax.steps == 1 && ax.from != ax.to)
                e.add(path + ".to", "must equal from when steps is 1 (a range of one value), got from " + num(ax.from) +
                                        ", to " + num(ax.to));
            if (ax.steps > 1 && !(ax.from < ax.to))
                e.add(path + ".to", "must be greater than from (" + num(ax.from) +
                                        "): ranges go upward; use a list for another order");
        }
    } else {
        e.add(path, "must be a number, a list of numbers or a range {\"from\", \"to\", \"steps\"}, got " + describe(v));
    }
    ax.ok = e.total() == before;
}

// ---- the protocol ---------------------------------------------------------------------------

// ---- the settings of a point: one schema for a spec's protocol and a point file -------------

// w_rel_min's allowed range lies below the prior's ceiling, so no floor can empty the prior.
static_assert(kWRelMinHigh < EstimatorSettings{}.w_rel_max, "protocol.w_rel_min must stay below w_rel_max");

// Reads the setting `k` (at `path`) if it is one; false for any other key, left to the caller.
bool read_setting(const std::string& k, const json& v, const std::string& path, PointSettings& s, Errors& e) {
    long long n = 0;
    if (k == "tolerance") read_number(v, path, 0, false, 1, s.estimator.tolerance, e);
    else if (k == "cpu_budget_s") read_number(v, path, 0, true, 1e9, s.estimator.cpu_budget_s, e);
    else if (k == "max_runs") {
        if (read_int(v, path, 1, 100000, n, e)) s.estimator.max_runs = static_cast<int>(n);
    } else if (k == "method") {
        if (v == "adaptive") s.estimator.method = EstimatorMethod::Adaptive;
        else if (v == "bisection") s.estimator.method = EstimatorMethod::Bisection;
        else e.add(path, "must be \"adaptive\" or \"bisection\", got " + describe(v));
    } else if (k == "cost_aware") read_bool(v, path, s.estimator.cost_aware, e);
    else if (k == "w_rel_min") read_number(v, path, kWRelMinLow, true, kWRelMinHigh, s.estimator.w_rel_min, e);
    else if (k == "w_prior") {
        if (v == "flat") s.w_prior_study = false;
        else if (v == "study") s.w_prior_study = true;
        else e.add(path, "must be \"flat\" or \"study\", got " + describe(v));
    }
    else if (k == "location_prior") {
        if (v == "flat") s.location_prior_study = false;
        else if (v == "study") s.location_prior_study = true;
        else e.add(path, "must be \"flat\" or \"study\", got " + describe(v));
    }
    else if (k == "F_guess") {
        s.F_guess_given = true;
        read_number(v, path, 0, false, 1e6, s.F_guess, e);
    } else if (k == "F_guess_L") {
        s.F_guess_L_given = true;
        read_number(v, path, 0, false, 1e6, s.F_guess_L, e);
    } else if (k == "batch") {
        if (read_int(v, path, 1, 16, n, e)) s.batch = static_cast<int>(n);
    } else if (k == "early_stop") read_bool(v, path, s.criterion.early_stop, e);
    else if (k == "t_max_long") read_number(v, path, 0, false, 1e8, s.t_max_long, e);
    else if (k == "max_undecided_share") read_number(v, path, 0, true, 1, s.max_undecided_share, e);
    else if (k == "observable") {
        if (v == "arrest_by_horizon") s.observable = Observable::ArrestByHorizon;
        else if (v == "verdict") s.observable = Observable::Verdict;
        else e.add(path, "must be \"arrest_by_horizon\" or \"verdict\", got " + describe(v));
    }
    else return false;
    return true;
}

// The rules between settings, once all are read.
void check_settings(const PointSettings& s, const std::string& prefix, Errors& e) {
    if (s.F_guess_given && s.F_guess_L_given) e.add(key_path(prefix, "F_guess"), "give either F_guess or F_guess_L, not both");
    if (s.w_prior_study && s.estimator.method != EstimatorMethod::Adaptive)
        e.add(key_path(prefix, "w_prior"), "\"study\" needs method \"adaptive\" (bisection has no width to learn)");
}

// ---- the protocol ---------------------------------------------------------------------------

struct Protocol {
    Scene scene;  // T0_over_Ecb, t_max, sample_dt, kick_dt, nl_skin, list_frame
    std::uint64_t seed = 1;
    PointSettings settings;
};

void parse_protocol(const json& p, Protocol& pr, Errors& e) {
    if (!require_object(p, "protocol", e)) return;
    for (auto it = p.begin(); it != p.end(); ++it) {
        const std::string& k = it.key();
        const json& v = *it;
        const std::string path = key_path("protocol", k);
        if (read_setting(k, v, path, pr.settings, e)) continue;
        if (k == "T0_over_Ecb") read_number(v, path, 0, false, 1e6, pr.scene.T0_over_Ecb, e);
        else if (k == "t_max") read_number(v, path, 0, false, 1e7, pr.scene.t_max, e);
        else if (k == "sample_dt") read_number(v, path, 0, false, 1e7, pr.scene.sample_dt, e);
        else if (k == "kick_dt") read_number(v, path, 0, false, 1e3, pr.scene.kick_dt, e);
        else if (k == "nl_skin") read_number(v, path, 0, false, 100, pr.scene.nl_skin, e);
        else if (k == "list_frame") {
            if (v.is_string()) pr.scene.list_frame = v.get<std::string>();
            else e.add(path, "must be a string (\"fixed\" or \"flow\")");
        }
        else if (k == "seed") read_seed(v, path, pr.seed, e);
        else if (k == "budget") e.add(path, "unknown key (the CPU budget of a point is cpu_budget_s)");
        else e.add(path, unknown_key_reason(k, " (see studies/SPEC.md for the protocol's keys)"));
    }
    check_settings(pr.settings, "protocol", e);
}

// ---- geometry -------------------------------------------------------------------------------

struct Geometry {
    double aspect = 2.0;
    double H_over_h = 1.5;
    bool H_absolute = false;
    double H = 0;
    double start_height = 0;  // the hot start below this height; 0: the whole box
};

void parse_geometry(const json& g, Geometry& geo, Errors& e) {
    if (!require_object(g, "geometry", e)) return;
    bool has_H = false, has_ratio = false;
    for (auto it = g.begin(); it != g.end(); ++it) {
        const std::string& k = it.key();
        const std::string path = key_path("geometry", k);
        if (k == "aspect") read_number(*it, path, 0, false, 100, geo.aspect, e);
        else if (k == "H_over_h") { has_ratio = true; read_number(*it, path, 0, false, 1000, geo.H_over_h, e); }
        else if (k == "H") {
            has_H = true;
            if (read_number(*it, path, 0, false, 1e6, geo.H, e)) geo.H_absolute = true;
        } else if (k == "start_height") read_number(*it, path, 0, false, 1e6, geo.start_height, e);
        else e.add(path, "unknown key (geometry has aspect, H_over_h or H, and start_height)");
    }
    if (has_H && has_ratio) e.add("geometry.H", "give either H or H_over_h, not both");
}

// ---- link -----------------------------------------------------------------------------------

struct Link {
    int named = -1;   // the parameter named as linked, even when the link is invalid
    bool ok = false;
    int target = -1, source = -1;
    double ratio = 0;
};

void parse_link(const json& l, Link& link, Errors& e) {
    if (!l.is_object()) {
        e.add("link", "must be an object such as {\"E_cb\": {\"ratio\": 6, \"of\": \"s_cb\"}}, got " + describe(l));
        return;
    }
    if (l.size() != 1) {
        e.add("link", "must name exactly one linked parameter, got " + std::to_string(l.size()));
        for (auto it = l.begin(); it != l.end(); ++it)
            if (link.named < 0) link.named = axis_index(it.key());
        return;
    }
    const std::size_t before = e.total();
    const std::string key = l.begin().key();
    const json& v = l.begin().value();
    const std::string path = key_path("link", key);
    const int t = axis_index(key);
    link.named = t;
    if (t < 0) e.add(path, "unknown parameter (one of L, h, E_cb, s_cb can be linked)");
    if (!require_object(v, path, e)) return;
    bool has_ratio = false, has_of = false;
    int s = -1;
    for (auto it = v.begin(); it != v.end(); ++it) {
        const std::string& k = it.key();
        if (k == "ratio") { has_ratio = true; read_number(*it, path + ".ratio", 0, false, 1e6, link.ratio, e); }
        else if (k == "of") {
            has_of = true;
            s = it->is_string() ? axis_index(it->get<std::string>()) : -1;
            if (s < 0) e.add(path + ".of", "must be one of \"L\", \"h\", \"E_cb\", \"s_cb\", got " + describe(*it));
            else if (s == t) e.add(path + ".of", "must name another parameter than the linked one");
        } else e.add(key_path(path, k), "unknown key (a link has ratio and of)");
    }
    if (!has_ratio) e.add(path + ".ratio", "is required");
    if (!has_of) e.add(path + ".of", "is required");
    if (e.total() == before) {
        link.ok = true;
        link.target = t;
        link.source = s;
    }
}

// ---- the points -----------------------------------------------------------------------------

struct Candidate {
    Values v{};
    std::size_t index = 0;  // position in the list (points) or in the grid's order
};

std::uint64_t saturating_mul(std::uint64_t a, std::uint64_t b) {
    if (a != 0 && b > UINT64_MAX / a) return UINT64_MAX;
    return a * b;
}

// The grid: candidates in the product order L, h, E_cb, s_cb (s_cb varying fastest).
bool parse_grid(const json& g, const Link& link, const SpecLimits& limits, std::vector<Candidate>& out, Errors& e) {
    if (!require_object(g, "grid", e)) return false;
    Axis axes[kAxes];
    bool ok = true;
    for (auto it = g.begin(); it != g.end(); ++it) {
        const std::string& k = it.key();
        const int a = axis_index(k);
        if (a < 0) {
            e.add(key_path("grid", k), unknown_key_reason(k, " (the axes are L, h, E_cb, s_cb)"));
            ok = false;
        } else if (a == link.named) {
            e.add("grid." + k, "is linked (link." + k + "): give it no values here");
            ok = false;
        } else {
            parse_axis(*it, "grid." + k, a, axes[a], e);
            ok = ok && axes[a].ok;
        }
    }
    const Scene defaults;
    for (int a = 0; a < kAxes; ++a) {
        if (axes[a].given || a == link.named) continue;
        if (a < 2) {
            e.add(std::string("grid.") + kAxisName[a], "is required");
            ok = false;
        } else {
            axes[a].given = axes[a].ok = true;
            axes[a].values.push_back(a == 2 ? defaults.E_cb : defaults.s_cb);
        }
    }
    if (!ok || (!link.ok && link.named >= 0)) return false;

    // Count before expanding: a huge grid costs nothing.
    std::uint64_t count = 1;
    std::string factors;
    for (int a = 0; a < kAxes; ++a) {
        if (a == link.target) continue;
        count = saturating_mul(count, axes[a].count());
        factors += std::string(factors.empty() ? "" : " x ") + kAxisName[a] + " " + std::to_string(axes[a].count());
    }
    if (count > limits.max_points) {
        e.add("grid", (count == UINT64_MAX ? std::string("has more than 1.8e19") : "has " + std::to_string(count)) +
                          " points (" + factors + "), above the limit of " + std::to_string(limits.max_points) +
                          " points of a study");
        return false;
    }
    for (int a = 0; a < kAxes; ++a) {
        if (a == link.target) continue;
        axes[a].expand();
        std::map<double, std::size_t> seen;
        for (std::size_t i = 0; i < axes[a].values.size(); ++i) {
            const auto r = seen.emplace(axes[a].values[i], i);
            if (!r.second) {
                const std::string p = std::string("grid.") + kAxisName[a];
                e.add(axes[a].range ? p : p + "[" + std::to_string(i) + "]",
                      axes[a].range ? "gives the value " + num(axes[a].values[i]) +
                                          " twice (after rounding to 12 significant digits): fewer steps"
                                    : "repeats " + p + "[" + std::to_string(r.first->second) + "] (" +
                                          num(axes[a].values[i]) + ")");
                ok = false;
                break;
            }
        }
    }
    if (!ok) return false;
    static const std::vector<double> none{0.0};
    const std::vector<double>* vals[kAxes];
    for (int a = 0; a < kAxes; ++a) vals[a] = a == link.target ? &none : &axes[a].values;
    out.reserve(static_cast<std::size_t>(count));
    for (double L : *vals[0])
        for (double h : *vals[1])
            for (double E : *vals[2])
                for (double s : *vals[3]) out.push_back({{L, h, E, s}, out.size()});
    return true;
}

bool parse_points(const json& p, const Link& link, const SpecLimits& limits, std::vector<Candidate>& out, Errors& e) {
    if (!p.is_array()) {
        e.add("points", "must be a list of points {\"L\", \"h\", \"E_cb\", \"s_cb\"}, got " + describe(p));
        return false;
    }
    if (p.empty()) {
        e.add("points", "must not be an empty list");
        return false;
    }
    if (p.size() > limits.max_points) {
        e.add("points", "has " + std::to_string(p.size()) + " points, above the limit of " +
                            std::to_string(limits.max_points) + " points of a study");
        return false;
    }
    const std::size_t before = e.total();
    const Scene defaults;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const std::string path = "points[" + std::to_string(i) + "]";
        const json& q = p[i];
        if (!require_object(q, path, e)) continue;
        Candidate c;
        c.index = i;
        c.v = {0.0, 0.0, defaults.E_cb, defaults.s_cb};
        bool given[kAxes] = {false, false, false, false};
        for (auto it = q.begin(); it != q.end(); ++it) {
            const std::string& k = it.key();
            const int a = axis_index(k);
            if (a < 0) e.add(key_path(path, k), unknown_key_reason(k, " (a point has L, h, E_cb, s_cb)"));
            else if (a == link.named) e.add(path + "." + k, "is linked (link." + k + "): leave it out of the points");
            else {
                given[a] = true;
                read_number(*it, path + "." + k, 0, false, kAxisMax[a], c.v[a], e);
            }
        }
        for (int a = 0; a < 2; ++a)
            if (!given[a] && a != link.named) e.add(path + "." + kAxisName[a], "is required");
        out.push_back(c);
    }
    return e.total() == before && (link.ok || link.named < 0);
}

// A scene field reported by complete_and_validate -> the spec's path and a note on its source.
std::pair<std::string, std::string> spec_field(const std::string& f, const std::string& point_path,
                                               const Geometry& geo, const Scene& s) {
    if (f == "aspect") return {"geometry.aspect", ""};
    if (f == "t_max" || f == "sample_dt" || f == "T0_over_Ecb" || f == "kick_dt" || f == "nl_skin" ||
        f == "list_frame")
        return {"protocol." + f, ""};
    if (f == "H")
        return {point_path + ".H", geo.H_absolute ? " (H = geometry.H)"
                                                  : " (H = geometry.H_over_h x h = " + num(geo.H_over_h) + " x " +
                                                        num(s.h) + " = " + num(s.H) + ")"};
    if (f == "start_height")
        return {point_path + ".start_height", " (start_height = geometry.start_height, H = " + num(s.H) + ")"};
    return {point_path + "." + f, ""};
}

}  // namespace

// ---- public ---------------------------------------------------------------------------------

std::uint64_t point_seed(std::uint64_t base, double L, double h, double E_cb, double s_cb) {
    auto bits = [](double x) {
        std::uint64_t u;
        std::memcpy(&u, &x, sizeof u);
        return u;
    };
    std::uint64_t z = splitmix64(base);
    z = splitmix64(z ^ bits(L));
    z = splitmix64(z ^ bits(h));
    z = splitmix64(z ^ bits(E_cb));
    return splitmix64(z ^ bits(s_cb));
}

std::string point_label(const PointSpec& p) {
    return label({p.scene.L, p.scene.h, p.scene.E_cb, p.scene.s_cb});
}

json spec_point_json(const PointSpec& p) {
    const Scene& s = p.scene;
    json j{{"L", s.L},           {"h", s.h}, {"E_cb", s.E_cb}, {"s_cb", s.s_cb},
                {"aspect", s.aspect}, {"H", s.H}, {"N", s.N},       {"seed", s.seed}};
    if (s.start_height != 0.0) j["start_height"] = s.start_height;
    return j;
}

bool read_priority(const json& v, int& out, std::vector<FieldError>& errors) {
    Errors e(1);
    long long p = 0;
    if (read_int(v, "priority", kMinPriority, kMaxPriority, p, e)) {
        out = static_cast<int>(p);
        return true;
    }
    for (FieldError& f : e.finish()) errors.push_back(std::move(f));
    return false;
}

std::string format_spec_errors(const std::vector<FieldError>& errors) {
    std::string out;
    for (const auto& e : errors) out += "error: spec field '" + e.field + "': " + e.reason + "\n";
    return out;
}

namespace {
// protocol.location_prior = "study": the pilots are the study's cheapest points (fewest
// particles, then the first in the spec's order), as many as the model that predicts the others
// has constants: two when the points vary along one parameter (a section: F_ex L against 1/L, or
// a line; E_cb and s_cb at a fixed ratio count as one), three otherwise (the master model). A
// study of no more points than that has only pilots: nothing to predict.
void assign_location_roles(std::vector<PointSpec>& points) {
    const Scene& first = points.front().scene;
    bool vL = false, vh = false, vE = false, vs = false, ratio = true;
    for (const PointSpec& p : points) {
        vL = vL || p.scene.L != first.L;
        vh = vh || p.scene.h != first.h;
        vE = vE || p.scene.E_cb != first.E_cb;
        vs = vs || p.scene.s_cb != first.s_cb;
        ratio = ratio && std::abs(p.scene.E_cb * first.s_cb - first.E_cb * p.scene.s_cb) <=
                             1e-9 * std::abs(first.E_cb * p.scene.s_cb);
    }
    if (vE && vs && ratio) vE = false;
    const int varying = vL + vh + vE + vs;
    const std::size_t pilots = std::min(points.size(), static_cast<std::size_t>(varying <= 1 ? 2 : 3));
    std::vector<std::size_t> order(points.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return points[a].scene.N < points[b].scene.N; });
    for (std::size_t r = 0; r < order.size(); ++r)
        points[order[r]].location_prior = r < pilots ? LocationPriorRole::Pilot : LocationPriorRole::FromPilots;
}
}  // namespace

SpecParse parse_spec(const json& j, const SpecLimits& limits) {
    SpecParse out;
    Errors e(limits.max_errors);
    if (!j.is_object()) {
        e.add("(spec)", "must be a JSON object, got " + describe(j));
        out.errors = e.finish();
        return out;
    }
    StudySpec& spec = out.spec;

    // name, description, priority
    if (!j.contains("name")) e.add("name", "is required");
    else if (!j["name"].is_string()) e.add("name", "must be a string, got " + describe(j["name"]));
    else {
        const std::string n = j["name"].get<std::string>();
        bool chars_ok = true;
        for (unsigned char c : n)
            chars_ok = chars_ok && ((c < 128 && std::isalnum(c)) || c == ' ' || c == '_' || c == '.' || c == '-');
        if (n.empty() || n.size() > 100) e.add("name", "must be 1 to 100 characters long, got " + std::to_string(n.size()));
        else if (!chars_ok) e.add("name", "may only contain letters, digits, spaces, '_', '.' and '-'");
        else if (n.front() == ' ' || n.back() == ' ') e.add("name", "must not begin or end with a space");
        else spec.name = n;
    }
    if (j.contains("description")) {
        const json& d = j["description"];
        if (!d.is_string()) e.add("description", "must be a string, got " + describe(d));
        else if (d.get_ref<const std::string&>().size() > 4000) e.add("description", "must be at most 4000 bytes long");
        else spec.description = d.get<std::string>();
    }
    if (j.contains("priority")) {
        long long p = 0;
        if (read_int(j["priority"], "priority", kMinPriority, kMaxPriority, p, e)) spec.priority = static_cast<int>(p);
    }
    for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& k = it.key();
        if (k == "name" || k == "description" || k == "priority" || k == "grid" || k == "points" || k == "link" ||
            k == "geometry" || k == "protocol")
            continue;
        if (axis_index(k) >= 0) e.add(k, "unknown key (the parameters of the points go in grid or points)");
        else if (k == "seed" || k == "method" || k == "tolerance" || k == "t_max")
            e.add(k, "unknown key (it belongs in protocol)");
        else if (k == "aspect" || k == "H" || k == "H_over_h") e.add(k, "unknown key (it belongs in geometry)");
        else e.add(key_path("", k), unknown_key_reason(k, ""));
    }

    Protocol pr;
    if (j.contains("protocol")) parse_protocol(j["protocol"], pr, e);
    spec.seed = pr.seed;
    Geometry geo;
    if (j.contains("geometry")) parse_geometry(j["geometry"], geo, e);
    Link link;
    if (j.contains("link")) parse_link(j["link"], link, e);

    std::vector<Candidate> cands;
    bool cands_ok = false;
    const bool has_grid = j.contains("grid"), has_points = j.contains("points");
    std::string where;  // "grid" or "points"
    if (has_grid && has_points) e.add("points", "give either grid or points, not both");
    else if (!has_grid && !has_points) e.add("grid", "one of grid or points is required");
    else if (has_grid) {
        where = "grid";
        cands_ok = parse_grid(j["grid"], link, limits, cands, e);
    } else {
        where = "points";
        cands_ok = parse_points(j["points"], link, limits, cands, e);
    }
    if (!cands_ok) {
        out.errors = e.finish();
        return out;
    }

    auto point_path = [&](const Candidate& c) {
        return where == "grid" ? "grid (" + label(c.v) + ")" : "points[" + std::to_string(c.index) + "]";
    };

    // Linked values, then (for a list) duplicates.
    if (link.ok) {
        const int t = link.target, s = link.source;
        for (Candidate& c : cands) {
            const double x = round12(link.ratio * c.v[s]);
            c.v[t] = x;
            if (!(std::isfinite(x) && x > 0 && x <= kAxisMax[t])) {
                e.add(point_path(c) + "." + kAxisName[t], "= " + num(link.ratio) + " x " + kAxisName[s] + " = " + num(x) +
                                                            " (link." + kAxisName[t] + "), must be in (0, " +
                                                            num(kAxisMax[t]) + "]");
                cands_ok = false;
            }
        }
    }
    if (where == "points") {
        std::map<Values, std::size_t> seen;
        for (const Candidate& c : cands) {
            const auto r = seen.emplace(c.v, c.index);
            if (!r.second) {
                e.add(point_path(c), "repeats points[" + std::to_string(r.first->second) + "] (" + label(c.v) + ")");
                cands_ok = false;
            }
        }
    }
    if (!cands_ok) {
        out.errors = e.finish();
        return out;
    }

    // Every point's scene must be valid (with F = 0).
    Scene base = pr.scene;
    base.aspect = geo.aspect;
    base.F = 0.0;
    base.N = 0;
    std::set<std::pair<std::string, std::string>> said;  // point-independent errors, said once
    std::size_t bad_points = 0;
    std::vector<PointSpec> points;
    points.reserve(cands.size());
    for (const Candidate& c : cands) {
        PointSpec ps;
        Scene& s = ps.scene;
        s = base;
        s.L = c.v[0];
        s.h = c.v[1];
        s.E_cb = c.v[2];
        s.s_cb = c.v[3];
        s.H = geo.H_absolute ? geo.H : geo.H_over_h * s.h;
        s.start_height = geo.start_height;
        s.seed = point_seed(pr.seed, s.L, s.h, s.E_cb, s.s_cb);
        const auto errs = complete_and_validate(s);
        bool point_bad = false;
        for (const FieldError& fe : errs) {
            const auto [field, note] = spec_field(fe.field, point_path(c), geo, s);
            if (field.rfind("protocol.", 0) == 0 || field.rfind("geometry.", 0) == 0) {
                if (said.emplace(field, fe.reason).second) e.add(field, fe.reason);
                continue;
            }
            if (!point_bad) ++bad_points;
            point_bad = true;
            if (bad_points <= kMaxPointsListed) e.add(field, fe.reason + note);
        }
        pr.settings.apply_to(ps);
        if (ps.t_max_long < s.t_max) {
            const std::string why = "must be at least t_max (" + num(s.t_max) + "), got " + num(ps.t_max_long);
            if (said.emplace("protocol.t_max_long", why).second) e.add("protocol.t_max_long", why);
        }
        points.push_back(std::move(ps));
    }
    if (bad_points > kMaxPointsListed)
        e.add(where, std::to_string(bad_points - kMaxPointsListed) + " more points fail validation (the first " +
                         std::to_string(kMaxPointsListed) + " are listed)");
    out.errors = e.finish();
    if (!out.errors.empty()) return out;
    if (pr.settings.location_prior_study) assign_location_roles(points);
    spec.points = std::move(points);
    return out;
}

std::string json_depth_error(const std::string& text, int max_depth) {
    int depth = 0;
    bool in_string = false, escaped = false;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (in_string) {
            if (escaped) escaped = false;
            else if (c == '\\') escaped = true;
            else if (c == '"') in_string = false;
        } else if (c == '"') in_string = true;
        else if (c == '[' || c == '{') {
            if (++depth > max_depth)
                return "nested deeper than " + std::to_string(max_depth) + " levels (at byte " + std::to_string(i) + ")";
        } else if ((c == ']' || c == '}') && depth > 0) --depth;
    }
    return "";
}

std::string stored_json_error(const std::string& text) {
    if (text.size() > kStoredJsonMaxBytes)
        return "the value has " + std::to_string(text.size()) + " bytes, above the limit of " +
               std::to_string(kStoredJsonMaxBytes) + " for a stored JSON value";
    std::string why = json_depth_error(text, kStoredJsonMaxDepth);
    return why.empty() ? why : why + ", the limit of a stored JSON value";
}

json parse_stored_json(const std::string& text, std::string* why) {
    std::string bad = stored_json_error(text);
    if (bad.empty()) {
        json j = json::parse(text, nullptr, false);
        if (!j.is_discarded()) return j;
        bad = "not JSON";
    }
    if (why) *why = std::move(bad);
    return json(json::value_t::discarded);
}

std::vector<FieldError> parse_json_text(const std::string& text, const SpecLimits& limits, json& parsed_out) {
    std::vector<FieldError> errors;
    if (text.size() > limits.max_bytes) {
        errors.push_back({"(json)", "the text has " + std::to_string(text.size()) + " bytes, above the limit of " +
                                        std::to_string(limits.max_bytes)});
        return errors;
    }
    // Nesting depth before parsing, so no input can make any parser recurse deeply.
    if (std::string why = json_depth_error(text, limits.max_depth); !why.empty()) {
        errors.push_back({"(json)", std::move(why)});
        return errors;
    }
    // Duplicate keys: the JSON library keeps the last silently; a text with one is refused.
    struct Frame {
        bool object;
        std::string path;
        std::set<std::string> keys;
        std::string key;
        std::size_t index = 0;
    };
    std::vector<Frame> stack;
    std::vector<FieldError> dups;
    auto child_path = [&]() -> std::string {
        if (stack.empty()) return "";
        Frame& f = stack.back();
        if (f.object) return key_path(f.path, f.key);
        return f.path + "[" + std::to_string(f.index++) + "]";
    };
    const json::parser_callback_t cb = [&](int, json::parse_event_t ev, json& parsed) {
        switch (ev) {
            case json::parse_event_t::object_start:
            case json::parse_event_t::array_start: {
                std::string p = child_path();
                stack.push_back({ev == json::parse_event_t::object_start, std::move(p), {}, {}, 0});
                break;
            }
            case json::parse_event_t::object_end:
            case json::parse_event_t::array_end:
                if (!stack.empty()) stack.pop_back();
                break;
            case json::parse_event_t::key:
                if (!stack.empty() && parsed.is_string()) {
                    Frame& f = stack.back();
                    f.key = parsed.get<std::string>();
                    if (!f.keys.insert(f.key).second && dups.size() < limits.max_errors)
                        dups.push_back({key_path(f.path, f.key),
                                        "given twice (the keys of a JSON object must differ)"});
                }
                break;
            case json::parse_event_t::value:
                if (!stack.empty() && !stack.back().object) ++stack.back().index;
                break;
        }
        return true;
    };
    // The library's messages quote the text near the error, which may hold any bytes: keep
    // them ASCII, so that every error can itself be written as JSON.
    auto ascii = [](std::string m) {
        for (char& c : m)
            if (static_cast<unsigned char>(c) >= 0x80 || static_cast<unsigned char>(c) < 0x20) c = '?';
        return m;
    };
    try {
        parsed_out = json::parse(text, cb, true, false);
    } catch (const json::out_of_range& ex) {  // a number beyond the range of a double
        errors.push_back({"(json)", "number out of range: " + ascii(ex.what())});
        return errors;
    } catch (const json::exception& ex) {
        errors.push_back({"(json)", "malformed JSON: " + ascii(ex.what())});
        return errors;
    }
    return dups;
}

SpecParse parse_spec_text(const std::string& text, const SpecLimits& limits) {
    SpecParse out;
    json j;
    std::vector<FieldError> errors = parse_json_text(text, limits, j);
    if (!errors.empty() && errors.front().field == "(json)") {
        out.errors = std::move(errors);
        return out;
    }
    out = parse_spec(j, limits);
    if (!errors.empty()) {  // duplicate keys, listed first, with the spec's other errors
        out.spec.points.clear();
        out.errors.insert(out.errors.begin(), errors.begin(), errors.end());
    }
    return out;
}

PointFileParse parse_point_file(const std::string& text) {
    PointFileParse out;
    json j;
    try {
        j = json::parse(text);
    } catch (const json::exception& ex) {
        out.errors.push_back({"(json)", std::string("malformed JSON: ") + ex.what()});
        return out;
    }
    if (!j.is_object()) {
        out.errors.push_back({"(point)", "must be a JSON object, got " + describe(j)});
        return out;
    }
    Errors e(SpecLimits{}.max_errors);
    PointSettings settings;
    json scene_part = json::object();
    for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& k = it.key();
        const std::string path = key_path("", k);
        if (read_setting(k, *it, path, settings, e)) continue;
        if (k == "budget") {  // deprecated: the name cpu_budget_s had before point files and specs shared it
            if (j.contains("cpu_budget_s")) e.add(path, "give cpu_budget_s only (budget is its deprecated name)");
            else read_setting("cpu_budget_s", *it, path, settings, e);
        } else if (k == "F") e.add(path, unknown_key_reason(k, ""));
        else scene_part[k] = *it;
    }
    check_settings(settings, "", e);
    if (settings.w_prior_study)
        e.add("w_prior", "must be \"flat\" in a point file: \"study\" learns the prior from a study's other points");
    if (settings.location_prior_study)
        e.add("location_prior",
              "must be \"flat\" in a point file: \"study\" predicts F_ex from a study's other points");
    scene_part["F"] = 0.0;  // validated as a scene with F = 0; each run sets its own F
    const SceneParse sp = parse_scene(scene_part);
    for (const FieldError& fe : sp.errors) e.add(fe.field, fe.reason);
    out.errors = e.finish();
    if (!out.errors.empty()) return out;
    PointSpec& p = out.point;
    p.scene = sp.scene;
    out.base_seed = sp.scene.seed;
    p.scene.seed = point_seed(out.base_seed, p.scene.L, p.scene.h, p.scene.E_cb, p.scene.s_cb);
    settings.apply_to(p);
    if (p.t_max_long < p.scene.t_max) {
        out.errors.push_back({"t_max_long", "must be at least t_max (" + num(p.scene.t_max) + "), got " +
                                                num(p.t_max_long)});
        out.point = PointSpec{};
    }
    return out;
}

}  // namespace wetsweep
