// The F_ex estimator: bracket, psychometric posterior, information-maximising proposals,
// bisection baseline. The rules and the reasons for them are in estimator.hpp.
#include "orchestrator/measure/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace wetsweep {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool finite_positive(double v) { return std::isfinite(v) && v > 0; }

// The settings with out-of-range values replaced by safe ones.
struct Config {
    EstimatorMethod method;
    double F0, r, tol, budget;
    int max_runs;
    double lapse, ls_min, ls_max;
    int nF, nS, nC, nB, U;
    double radius;
    bool cost_aware;
    double cost_h;
    WidthPrior prior;  // flat, or a valid mixture (ln_sd > 0, flat_weight in [0, 1])
    // A location prior: the bracket phase climbs the ladder around F0 (the prediction) whose
    // first rung is h from it (in ln F).
    bool located = false;
    double h = 0;
};

Config sanitize(const EstimatorSettings& s) {
    Config c;
    c.method = s.method;
    c.F0 = finite_positive(s.F_guess) ? s.F_guess : 1.0;
    c.r = (std::isfinite(s.bracket_factor) && s.bracket_factor > 1.0001) ? s.bracket_factor : 2.0;
    c.tol = std::isfinite(s.tolerance) ? s.tolerance : 0;
    c.budget = (std::isfinite(s.cpu_budget_s) && s.cpu_budget_s > 0) ? s.cpu_budget_s : kInf;
    c.max_runs = s.max_runs > 0 ? s.max_runs : std::numeric_limits<int>::max();
    c.lapse = std::isfinite(s.lapse) ? std::clamp(s.lapse, 1e-4, 0.2) : 0.01;
    double wmin = finite_positive(s.w_rel_min) ? s.w_rel_min : 0.01;
    double wmax = finite_positive(s.w_rel_max) ? s.w_rel_max : 0.3;
    wmin = std::clamp(wmin, 1e-5, 10.0);
    wmax = std::clamp(wmax, 1e-5, 10.0);
    if (wmax < wmin) std::swap(wmin, wmax);
    if (wmax < wmin * 1.01) wmax = wmin * 1.01;
    c.ls_min = std::log(wmin);
    c.ls_max = std::log(wmax);
    c.nF = std::clamp(s.grid_F, 16, 4096);
    c.nS = std::clamp(s.grid_w, 1, 256);
    c.nC = std::clamp(s.grid_candidates, 3, 1024);
    c.nB = std::clamp(s.max_branches, 1, 1024);
    c.U = std::max(1, s.max_undecided_per_F);
    c.radius = (std::isfinite(s.undecided_radius) && s.undecided_radius >= 0) ? s.undecided_radius : 0.005;
    c.cost_aware = s.cost_aware;
    c.cost_h = (std::isfinite(s.cost_bandwidth) && s.cost_bandwidth > 0) ? std::clamp(s.cost_bandwidth, 1e-4, 1.0) : 0.01;
    c.prior = s.w_prior;
    if (!c.prior.flat && !(std::isfinite(c.prior.ln_mean) && std::isfinite(c.prior.ln_sd) && c.prior.ln_sd > 0 &&
                           std::isfinite(c.prior.flat_weight)))
        c.prior = WidthPrior{};
    c.prior.ln_sd = std::clamp(c.prior.ln_sd, 1e-3, 1e3);
    c.prior.flat_weight = std::clamp(c.prior.flat_weight, 0.0, 1.0);
    const LocationPrior& loc = s.location;
    if (loc.given && finite_positive(loc.F)) {
        c.located = true;
        c.F0 = loc.F;
        const double sd = finite_positive(loc.ln_sd) ? loc.ln_sd : 0;
        const double w = std::max(finite_positive(loc.w_rel) ? loc.w_rel : 0.0, std::exp(c.ls_min));
        c.h = std::min(std::max(kLocationPriorSpan * sd, kLocationPriorMinWidths * w), std::log(c.r));
    }
    return c;
}

// The ladder of a location prior, in x = ln(F / F0): rungs at 0 and +-u_j, u_1 = h, each step
// out as long as the distance already covered (at least h, at most ln r): h, 2h, 4h, ...
double rung(const Config& c, int j) {
    double u = 0;
    for (int i = 0; i < j; ++i) u += std::min(std::max(c.h, u), std::log(c.r));
    return u;
}
// The first rung strictly below x, and strictly above.
double rung_below(const Config& c, double x) {
    const double eps = 1e-9 * c.h;
    if (x > eps) {
        int j = 0;
        while (rung(c, j + 1) < x - eps) ++j;
        return rung(c, j);
    }
    int j = 1;
    while (-rung(c, j) >= x - eps) ++j;
    return -rung(c, j);
}
double rung_above(const Config& c, double x) { return -rung_below(c, -x); }

// Decided runs grouped by amplitude: distinct ln F, ascending, with the counts of each outcome.
struct Decided {
    std::vector<double> x, F;  // ln F and F
    std::vector<int> nf, na;
    bool any_flow = false, any_arr = false;
    double min_flow = kInf, max_arr = 0;  // amplitudes (not logs)
};

Decided group(const std::vector<Trial>& trials) {
    std::vector<std::pair<double, bool>> v;  // (F, flowed)
    Decided d;
    for (const Trial& t : trials) {
        if (t.outcome == Outcome::Undecided || !finite_positive(t.F)) continue;
        const bool flow = t.outcome == Outcome::Flowing;
        v.emplace_back(t.F, flow);
        if (flow) {
            d.any_flow = true;
            d.min_flow = std::min(d.min_flow, t.F);
        } else {
            d.any_arr = true;
            d.max_arr = std::max(d.max_arr, t.F);
        }
    }
    std::sort(v.begin(), v.end());
    for (std::size_t i = 0; i < v.size();) {
        std::size_t j = i;
        int nf = 0, na = 0;
        while (j < v.size() && v[j].first == v[i].first) {
            (v[j].second ? nf : na)++;
            ++j;
        }
        d.x.push_back(std::log(v[i].first));
        d.F.push_back(v[i].first);
        d.nf.push_back(nf);
        d.na.push_back(na);
        i = j;
    }
    return d;
}

// ln F of the undecided runs (positive amplitudes only), ascending.
std::vector<double> undecided_logs(const std::vector<Trial>& trials) {
    std::vector<double> u;
    for (const Trial& t : trials)
        if (t.outcome == Outcome::Undecided && finite_positive(t.F)) u.push_back(std::log(t.F));
    std::sort(u.begin(), u.end());
    return u;
}

int count_near(const std::vector<double>& sorted, double x, double radius) {
    auto a = std::lower_bound(sorted.begin(), sorted.end(), x - radius);
    auto b = std::upper_bound(sorted.begin(), sorted.end(), x + radius);
    return static_cast<int>(b - a);
}

// The link p(z) = lapse + (1 - 2 lapse) Phi(z), tabulated with log p and log(1 - p) for linear
// interpolation. Beyond |z| = zmax it is constant to far better than 1e-9 relative (lapse >= 1e-4).
struct Link {
    static constexpr double zmax = 7.5;
    static constexpr int per = 64;  // table points per unit of z
    int n;
    std::vector<double> P, LP, LQ;
    explicit Link(double lapse) {
        n = static_cast<int>(2 * zmax * per) + 1;
        P.resize(n);
        LP.resize(n);
        LQ.resize(n);
        for (int i = 0; i < n; ++i) {
            const double z = -zmax + static_cast<double>(i) / per;
            const double p = lapse + (1 - 2 * lapse) * 0.5 * std::erfc(-z / std::sqrt(2.0));
            const double q = lapse + (1 - 2 * lapse) * 0.5 * std::erfc(z / std::sqrt(2.0));
            P[i] = p;
            LP[i] = std::log(p);
            LQ[i] = std::log(q);
        }
    }
    void locate(double z, int& i, double& f) const {
        double t = (z + zmax) * per;
        if (!(t > 0)) t = 0;  // also catches NaN
        if (t > n - 1) t = n - 1;
        i = std::min(static_cast<int>(t), n - 2);
        f = t - i;
    }
    double p(double z) const {
        int i;
        double f;
        locate(z, i, f);
        return P[i] + f * (P[i + 1] - P[i]);
    }
};

// A posterior on a cell-centred grid: mu_j = mu_a + (j + 1/2) dmu (ln F_ex), ln s_i likewise
// over [ls_a, ls_b]. post[i * nF + j], normalised to 1.
struct Grid {
    double mu_a = 0, dmu = 1, ls_a = 0, dls = 1;
    int nF = 0, nS = 0;
    std::vector<double> inv_s, post;
    double mu(int j) const { return mu_a + (j + 0.5) * dmu; }
    double mu_b() const { return mu_a + nF * dmu; }
};

// The log prior mass of each of the nS cells of ln s over [ls_a, ls_b] (WidthPrior); empty
// when flat (the flat prior adds nothing, so flat posteriors are exactly what they always were).
std::vector<double> width_log_prior(const WidthPrior& w, double ls_a, double ls_b, int nS) {
    if (w.flat) return {};
    auto Phi = [&](double x) { return 0.5 * std::erfc(-(x - w.ln_mean) / (w.ln_sd * std::sqrt(2.0))); };
    const double Z = Phi(ls_b) - Phi(ls_a);  // the normal's mass on the range (truncation)
    const double dls = (ls_b - ls_a) / nS;
    std::vector<double> lp(nS);
    for (int i = 0; i < nS; ++i) {
        const double normal = Z > 1e-300 ? (Phi(ls_a + (i + 1) * dls) - Phi(ls_a + i * dls)) / Z : 1.0 / nS;
        const double m = (1 - w.flat_weight) * normal + w.flat_weight / nS;
        lp[i] = std::log(std::max(m, 1e-300));
    }
    return lp;
}

Grid compute_grid(const Decided& d, const Link& link, double mu_a, double mu_b, int nF, double ls_a,
                  double ls_b, int nS, const WidthPrior& prior) {
    Grid g;
    g.mu_a = mu_a;
    g.dmu = (mu_b - mu_a) / nF;
    g.ls_a = ls_a;
    g.dls = (ls_b - ls_a) / nS;
    g.nF = nF;
    g.nS = nS;
    g.inv_s.resize(nS);
    for (int i = 0; i < nS; ++i) g.inv_s[i] = std::exp(-(ls_a + (i + 0.5) * g.dls));
    g.post.assign(static_cast<std::size_t>(nF) * nS, 0.0);
    const double hiP = link.LP[link.n - 1], hiQ = link.LQ[link.n - 1];  // z >= zmax
    const double loP = link.LP[0], loQ = link.LQ[0];                    // z <= -zmax
    std::vector<double> diff(nF + 1);
    for (int i = 0; i < nS; ++i) {
        double* L = &g.post[static_cast<std::size_t>(i) * nF];
        std::fill(diff.begin(), diff.end(), 0.0);
        const double is = g.inv_s[i];
        const double b = g.dmu * is;  // z_j = a - b j, decreasing in j
        for (std::size_t k = 0; k < d.x.size(); ++k) {
            const double nf = d.nf[k], na = d.na[k];
            const double a = (d.x[k] - g.mu(0)) * is;
            // j < j1: z >= zmax; j >= j2: z <= -zmax; in between: the table.
            const double t1 = std::clamp((a - Link::zmax) / b, -1.0, static_cast<double>(nF));
            const double t2 = std::clamp((a + Link::zmax) / b, -1.0, static_cast<double>(nF));
            const int j1 = std::clamp(static_cast<int>(std::ceil(t1)), 0, nF);
            const int j2 = std::clamp(static_cast<int>(std::floor(t2)) + 1, j1, nF);
            const double chi = nf * hiP + na * hiQ, clo = nf * loP + na * loQ;
            diff[0] += chi;
            diff[j1] -= chi;
            diff[j2] += clo;
            diff[nF] -= clo;
            for (int j = j1; j < j2; ++j) {
                int ti;
                double f;
                link.locate(a - b * j, ti, f);
                const double lp = link.LP[ti] + f * (link.LP[ti + 1] - link.LP[ti]);
                const double lq = link.LQ[ti] + f * (link.LQ[ti + 1] - link.LQ[ti]);
                L[j] += nf * lp + na * lq;
            }
        }
        double run = 0;
        for (int j = 0; j < nF; ++j) {
            run += diff[j];
            L[j] += run;
        }
    }
    // Flat prior in ln F_ex on equal cells; in ln s flat or the WidthPrior's cell masses.
    const std::vector<double> lp = width_log_prior(prior, ls_a, ls_b, nS);
    if (!lp.empty())
        for (int i = 0; i < nS; ++i)
            for (int j = 0; j < nF; ++j) g.post[static_cast<std::size_t>(i) * nF + j] += lp[i];
    double mx = -kInf;
    for (double v : g.post) mx = std::max(mx, v);
    if (!std::isfinite(mx)) mx = 0;
    double sum = 0;
    for (double& v : g.post) {
        v = std::exp(v - mx);
        sum += v;
    }
    if (!(sum > 0)) {
        const double u = 1.0 / g.post.size();
        for (double& v : g.post) v = u;
    } else {
        for (double& v : g.post) v /= sum;
    }
    return g;
}

std::vector<double> marginal_mu(const Grid& g, const std::vector<double>& post) {
    std::vector<double> m(g.nF, 0.0);
    for (int i = 0; i < g.nS; ++i)
        for (int j = 0; j < g.nF; ++j) m[j] += post[static_cast<std::size_t>(i) * g.nF + j];
    return m;
}

std::vector<double> marginal_s(const Grid& g) {
    std::vector<double> m(g.nS, 0.0);
    for (int i = 0; i < g.nS; ++i)
        for (int j = 0; j < g.nF; ++j) m[i] += g.post[static_cast<std::size_t>(i) * g.nF + j];
    return m;
}

// Quantile of a cell mass function (cell i covers [a + i h, a + (i+1) h], mass uniform within).
double quantile(const std::vector<double>& m, double a, double h, double q) {
    double tot = 0;
    for (double v : m) tot += v;
    const double target = q * tot;
    double c = 0;
    for (std::size_t i = 0; i < m.size(); ++i) {
        if (c + m[i] >= target && m[i] > 0) return a + h * (i + std::clamp((target - c) / m[i], 0.0, 1.0));
        c += m[i];
    }
    return a + h * m.size();
}

// The posterior of (ln F_ex, ln s) given the decided runs (needs at least one of them).
Grid posterior(const Config& c, const Decided& d, const Link& link) {
    const double pad = std::log(1.5);
    const double ca = d.x.front() - pad, cb = d.x.back() + pad;
    const int ncF = 256, ncS = std::min(c.nS, 8);
    const Grid coarse = compute_grid(d, link, ca, cb, ncF, c.ls_min, c.ls_max, ncS, c.prior);
    const std::vector<double> mc = marginal_mu(coarse, coarse.post);
    double a = quantile(mc, coarse.mu_a, coarse.dmu, 1e-4) - 3 * coarse.dmu;
    double b = quantile(mc, coarse.mu_a, coarse.dmu, 1 - 1e-4) + 3 * coarse.dmu;
    a = std::max(a, ca);
    b = std::min(b, cb);
    Grid g;
    for (int attempt = 0;; ++attempt) {
        g = compute_grid(d, link, a, b, c.nF, c.ls_min, c.ls_max, c.nS, c.prior);
        if (attempt == 3) break;
        // Mass piling up against an edge the coarse pass put too close: widen that side.
        const std::vector<double> m = marginal_mu(g, g.post);
        const int e = std::max(1, c.nF / 50);
        double ml = 0, mr = 0;
        for (int j = 0; j < e; ++j) {
            ml += m[j];
            mr += m[c.nF - 1 - j];
        }
        const double wdt = b - a;
        bool grow = false;
        if (ml > 1e-4 && a > ca) {
            a = std::max(ca, a - wdt);
            grow = true;
        }
        if (mr > 1e-4 && b < cb) {
            b = std::min(cb, b + wdt);
            grow = true;
        }
        if (!grow) break;
    }
    return g;
}

void xlogx_acc(double v, double& acc) {
    if (v > 0) acc += v * std::log(v);
}

// P(flow | x, theta) over the grid, for the amplitude ln F = x.
void flow_prob(const Grid& g, const Link& link, double x, std::vector<double>& p) {
    p.resize(g.post.size());
    const double phi = link.P[link.n - 1], plo = link.P[0];
    for (int i = 0; i < g.nS; ++i) {
        const double is = g.inv_s[i];
        double* row = &p[static_cast<std::size_t>(i) * g.nF];
        // z_j = a - b j; saturated (constant) outside [j1, j2), as in compute_grid.
        const double a = (x - g.mu(0)) * is, b = g.dmu * is;
        const double t1 = std::clamp((a - Link::zmax) / b, -1.0, static_cast<double>(g.nF));
        const double t2 = std::clamp((a + Link::zmax) / b, -1.0, static_cast<double>(g.nF));
        const int j1 = std::clamp(static_cast<int>(std::ceil(t1)), 0, g.nF);
        const int j2 = std::clamp(static_cast<int>(std::floor(t2)) + 1, j1, g.nF);
        for (int j = 0; j < j1; ++j) row[j] = phi;
        for (int j = j1; j < j2; ++j) row[j] = link.p(a - b * j);
        for (int j = j2; j < g.nF; ++j) row[j] = plo;
    }
}

struct Branch {
    double w;
    std::vector<double> post;
};

// Every branch splits in two by the outcome of a run with flow probabilities p; keeps at most
// nB branches by systematic resampling (deterministic offsets 1/2).
void split(std::vector<Branch>& br, const std::vector<double>& p, int nB) {
    std::vector<Branch> out;
    out.reserve(2 * br.size());
    for (const Branch& b : br) {
        double pf = 0;
        for (std::size_t t = 0; t < p.size(); ++t) pf += b.post[t] * p[t];
        pf = std::clamp(pf, 0.0, 1.0);
        const double pa = 1 - pf;
        if (b.w * pf > 1e-300 && pf > 0) {
            Branch f{b.w * pf, b.post};
            for (std::size_t t = 0; t < p.size(); ++t) f.post[t] *= p[t] / pf;
            out.push_back(std::move(f));
        }
        if (b.w * pa > 1e-300 && pa > 0) {
            Branch a{b.w * pa, b.post};
            for (std::size_t t = 0; t < p.size(); ++t) a.post[t] *= (1 - p[t]) / pa;
            out.push_back(std::move(a));
        }
    }
    double tot = 0;
    for (const Branch& b : out) tot += b.w;
    if (out.empty() || !(tot > 0)) return;  // keep the old branches (cannot happen with lapse > 0)
    for (Branch& b : out) b.w /= tot;
    if (static_cast<int>(out.size()) > nB) {
        std::vector<int> count(out.size(), 0);
        double cum = 0;
        std::size_t idx = 0;
        for (int s = 0; s < nB; ++s) {
            const double u = (s + 0.5) / nB;
            while (idx + 1 < out.size() && cum + out[idx].w < u) cum += out[idx++].w;
            count[idx]++;
        }
        std::vector<Branch> kept;
        for (std::size_t t = 0; t < out.size(); ++t)
            if (count[t] > 0) kept.push_back({static_cast<double>(count[t]) / nB, std::move(out[t].post)});
        out = std::move(kept);
    }
    br = std::move(out);
}

// What a run at ln F is expected to cost (in events) and how likely it is to end undecided, from the runs
// already at the point (estimator.hpp, "Cost-aware proposals").
class RunCosts {
public:
    RunCosts(const std::vector<Trial>& trials, double bandwidth) : h_(bandwidth) {
        double n = 0, nu = 0, sc = 0, nc = 0;
        for (const Trial& t : trials) {
            if (!finite_positive(t.F)) continue;
            const bool u = t.outcome == Outcome::Undecided;
            const double cost = std::isfinite(t.events) && t.events > 0 ? t.events : 0;
            runs_.push_back({std::log(t.F), u, cost});
            n += 1;
            nu += u;
            if (cost > 0) {
                sc += cost;
                nc += 1;
            }
        }
        // Sorted, so sums do not depend on the order of the trials.
        std::sort(runs_.begin(), runs_.end(), [](const Run& a, const Run& b) {
            return a.x < b.x || (a.x == b.x && (a.u < b.u || (a.u == b.u && a.cost < b.cost)));
        });
        any_undecided_ = nu > 0;
        any_cost_ = nc > 0;
        mean_u_ = n > 0 ? nu / n : 0;
        mean_cost_ = nc > 0 ? sc / nc : 1;
    }
    // (1 - P_u) / cost: the factor of the information gain.
    double decided_per_cost(double x) const {
        if (!any_undecided_ && !any_cost_) return 1;
        double wsum = 1, usum = mean_u_, wc = 1, csum = mean_cost_;  // the prior weighs one run
        const double reach = 4 * h_;
        auto it = std::lower_bound(runs_.begin(), runs_.end(), x - reach, [](const Run& r, double v) { return r.x < v; });
        for (; it != runs_.end() && it->x <= x + reach; ++it) {
            const double z = (it->x - x) / h_;
            const double k = std::exp(-0.5 * z * z);
            wsum += k;
            usum += k * it->u;
            if (it->cost > 0) {
                wc += k;
                csum += k * it->cost;
            }
        }
        const double pu = any_undecided_ ? usum / wsum : 0;
        const double cost = any_cost_ ? csum / wc : 1;
        return (1 - pu) / cost;
    }

private:
    struct Run {
        double x;
        bool u;
        double cost;
    };
    std::vector<Run> runs_;
    double h_;
    bool any_undecided_ = false, any_cost_ = false;
    double mean_u_ = 0, mean_cost_ = 1;
};

// Everything estimate() and propose() need.
struct Analysis {
    Config c;
    Decided d;
    std::vector<double> undecided;  // ln F, sorted
    Estimate e;
    bool have_post = false;
    Grid g;
    // Bisection: the closest pair with different outcomes.
    double pair_lo = 0, pair_hi = 0;
};

Analysis analyse(const EstimatorSettings& settings, const std::vector<Trial>& trials) {
    Analysis an;
    an.c = sanitize(settings);
    const Config& c = an.c;
    an.d = group(trials);
    an.undecided = undecided_logs(trials);
    Estimate& e = an.e;
    e.runs = static_cast<int>(trials.size());
    std::vector<double> cpu;  // summed in sorted order: the total does not depend on the trials' order
    for (const Trial& t : trials) {
        if (t.outcome == Outcome::Flowing && finite_positive(t.F)) e.flowing++;
        else if (t.outcome == Outcome::Arrested && finite_positive(t.F)) e.arrested++;
        else if (t.outcome == Outcome::Undecided) e.undecided++;
        if (std::isfinite(t.cpu_s) && t.cpu_s > 0) cpu.push_back(t.cpu_s);
    }
    std::sort(cpu.begin(), cpu.end());
    for (double v : cpu) e.cpu_s += v;
    const Decided& d = an.d;
    e.bracketed = d.any_flow && d.any_arr;
    e.rel_half_width = kInf;
    if (!e.bracketed) {
        // F_ex is the next amplitude to try.
        if (d.any_flow) {
            e.lo = 0;
            e.hi = d.min_flow;
            e.F_ex = c.located ? c.F0 * std::exp(rung_below(c, std::log(d.min_flow / c.F0))) : d.min_flow / c.r;
        } else if (d.any_arr) {
            e.lo = d.max_arr;
            e.hi = kInf;
            e.F_ex = c.located ? c.F0 * std::exp(rung_above(c, std::log(d.max_arr / c.F0))) : d.max_arr * c.r;
        } else {
            e.lo = 0;
            e.hi = kInf;
            e.F_ex = c.F0;
        }
    } else if (c.method == EstimatorMethod::Bisection) {
        // Closest pair of different outcomes: adjacent in amplitude order (an amplitude with both
        // outcomes is a pair of distance 0).
        double best = kInf;
        for (std::size_t k = 0; k < d.x.size() && best > 0; ++k)
            if (d.nf[k] > 0 && d.na[k] > 0) {
                best = 0;
                an.pair_lo = an.pair_hi = d.F[k];
            }
        for (std::size_t k = 0; best > 0 && k + 1 < d.x.size(); ++k) {
            if ((d.nf[k] > 0) == (d.nf[k + 1] > 0)) continue;
            const double lo = d.F[k], hi = d.F[k + 1];
            if (hi - lo < best) {
                best = hi - lo;
                an.pair_lo = lo;
                an.pair_hi = hi;
            }
        }
        e.lo = an.pair_lo;
        e.hi = an.pair_hi;
        e.F_ex = 0.5 * (an.pair_lo + an.pair_hi);
        e.rel_half_width = 0.5 * (e.hi - e.lo) / e.F_ex;
    } else {
        const Link link(c.lapse);
        an.g = posterior(c, d, link);
        an.have_post = true;
        const Grid& g = an.g;
        const std::vector<double> m = marginal_mu(g, g.post);
        e.F_ex = std::exp(quantile(m, g.mu_a, g.dmu, 0.5));
        e.lo = std::exp(quantile(m, g.mu_a, g.dmu, 0.025));
        e.hi = std::exp(quantile(m, g.mu_a, g.dmu, 0.975));
        e.w_rel = std::exp(quantile(marginal_s(g), g.ls_a, g.dls, 0.5));
        e.w = e.w_rel * e.F_ex;
        e.rel_half_width = 0.5 * (e.hi - e.lo) / e.F_ex;
    }
    if (e.bracketed && e.rel_half_width < c.tol) {
        e.done = true;
        e.stop_reason = "tolerance";
    } else if (e.cpu_s >= c.budget) {
        e.done = true;
        e.stop_reason = "cpu_budget";
    } else if (e.runs >= c.max_runs) {
        e.done = true;
        e.stop_reason = "max_runs";
    }
    return an;
}

bool same_amplitude(double a, double b) { return std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b)); }

// Bracket phase: geometric expansion, runs in flight assumed to continue the trend.
std::vector<double> bracket_amplitudes(const Analysis& an, const std::vector<Proposal>& pending, int k) {
    const Config& c = an.c;
    std::vector<double> used;
    for (const Proposal& p : pending) used.push_back(p.F);
    std::vector<double> out;
    auto usable = [&](double F) {
        if (!finite_positive(F)) return false;
        for (double u : used)
            if (same_amplitude(u, F)) return false;
        return count_near(an.undecided, std::log(F), c.radius) < c.U;
    };
    if (c.located) {
        // The ladder around the prediction: down from the smallest flowing amplitude, up from
        // the largest arrested one, or 0, +u_1, -u_1, +u_2, ... while nothing is decided.
        double down = an.d.any_flow ? std::log(an.d.min_flow / c.F0) : 0, up = an.d.any_arr ? std::log(an.d.max_arr / c.F0) : 0;
        for (int step = 0; static_cast<int>(out.size()) < k && step < 4000; ++step) {
            double x;
            if (an.d.any_flow) x = down = rung_below(c, down);
            else if (an.d.any_arr) x = up = rung_above(c, up);
            else x = step == 0 ? 0 : (step % 2 == 1 ? rung(c, (step + 1) / 2) : -rung(c, (step + 1) / 2));
            const double F = c.F0 * std::exp(x);
            if (usable(F)) {
                out.push_back(F);
                used.push_back(F);
            }
        }
    }
    for (int step = 0; static_cast<int>(out.size()) < k && step < 4000; ++step) {
        double F;
        if (an.d.any_flow) {
            F = an.d.min_flow * std::pow(c.r, -(step + 1));
        } else if (an.d.any_arr) {
            F = an.d.max_arr * std::pow(c.r, step + 1);
        } else {
            const int j = (step + 1) / 2;  // 0, 1, -1, 2, -2, ...
            F = c.F0 * std::pow(c.r, step % 2 == 1 ? j : -j);
        }
        if (usable(F)) {
            out.push_back(F);
            used.push_back(F);
        }
    }
    while (static_cast<int>(out.size()) < k) out.push_back(out.empty() ? c.F0 : out.back());  // unreachable in practice
    return out;
}

// Bisection: midpoints of the largest gaps within the closest pair.
std::vector<double> bisection_amplitudes(const Analysis& an, const std::vector<Proposal>& pending, int k) {
    const Config& c = an.c;
    const double a = an.pair_lo, b = an.pair_hi;
    std::vector<double> pts{a, b};
    for (const Proposal& p : pending)
        if (p.F > a && p.F < b) pts.push_back(p.F);
    for (double lu : an.undecided) {
        const double F = std::exp(lu);
        if (F > a && F < b && count_near(an.undecided, lu, c.radius) >= c.U) pts.push_back(F);
    }
    std::vector<double> out;
    for (int n = 0; n < k; ++n) {
        std::sort(pts.begin(), pts.end());
        std::size_t best = 0;
        double gap = -1;
        for (std::size_t t = 0; t + 1 < pts.size(); ++t)
            if (pts[t + 1] - pts[t] > gap) {
                gap = pts[t + 1] - pts[t];
                best = t;
            }
        const double F = 0.5 * (pts[best] + pts[best + 1]);
        out.push_back(F);
        pts.push_back(F);
    }
    return out;
}

// Adaptive: greedy maximisation of the expected information about ln F_ex.
// With options (continuations of undecided runs, plan_round): a slot goes to the option whose
// gain * p_decide / events beats the best new amplitude's score; chosen[n] is its index, or -1
// for a new run.
std::vector<double> adaptive_amplitudes(const Analysis& an, const std::vector<Trial>& trials,
                                       const std::vector<Proposal>& pending, int k,
                                       const std::vector<ContinuationOption>& options = {},
                                       std::vector<int>* chosen = nullptr) {
    const Config& c = an.c;
    const Grid& g = an.g;
    const Link link(c.lapse);

    // Candidates: log-spaced over the central part of the posterior of ln F_ex, widened by 10%.
    const std::vector<double> m = marginal_mu(g, g.post);
    double ca = quantile(m, g.mu_a, g.dmu, 5e-4), cb = quantile(m, g.mu_a, g.dmu, 1 - 5e-4);
    const double wd = std::max(cb - ca, 4 * g.dmu);
    const double mid = 0.5 * (ca + cb);
    ca = mid - 0.6 * wd;
    cb = mid + 0.6 * wd;
    std::vector<double> cand(c.nC), value(c.nC, 1.0);
    for (int t = 0; t < c.nC; ++t) cand[t] = ca + (cb - ca) * t / (c.nC - 1);
    if (c.cost_aware) {
        const RunCosts costs(trials, c.cost_h);
        for (int t = 0; t < c.nC; ++t) value[t] = costs.decided_per_cost(cand[t]);
    }

    // Avoid amplitudes that keep coming out undecided.
    std::vector<int> nu(c.nC);
    int min_nu = std::numeric_limits<int>::max();
    for (int t = 0; t < c.nC; ++t) {
        nu[t] = count_near(an.undecided, cand[t], c.radius);
        min_nu = std::min(min_nu, nu[t]);
    }
    const int limit = std::max(c.U, min_nu + 1);  // allowed: nu < limit
    // One batch spreads over different amplitudes: a candidate already in flight or already
    // proposed in this batch is skipped (when the posterior is narrower than the step, the
    // neighbouring candidate is as informative).
    std::vector<char> taken(c.nC, 0);
    for (int t = 0; t < c.nC; ++t)
        for (const Proposal& q : pending)
            if (same_amplitude(q.F, std::exp(cand[t]))) taken[t] = 1;

    std::vector<Branch> br{{1.0, g.post}};
    std::vector<double> p;
    for (const Proposal& q : pending) {
        if (!finite_positive(q.F)) continue;
        flow_prob(g, link, std::log(q.F), p);
        split(br, p, c.nB);
    }

    std::vector<double> out;
    std::vector<char> option_taken(options.size(), 0);
    // The entropies are taken over bins of a few grid cells (at most 64 bins): the fine grid
    // resolves ln F_ex far below the posterior width, so this changes the scores very little
    // and saves most of the logarithms.
    const int bs = (g.nF + 63) / 64, nbins = (g.nF + bs - 1) / bs;
    std::vector<double> Pf(g.nF), PB(nbins);
    std::vector<std::vector<double>> M;  // binned marginal of ln F_ex in each branch
    std::vector<double> HM;              // its sum of m log m
    for (int n = 0; n < k; ++n) {
        M.assign(br.size(), std::vector<double>(nbins, 0.0));
        HM.assign(br.size(), 0.0);
        for (std::size_t bi = 0; bi < br.size(); ++bi) {
            const std::vector<double> m = marginal_mu(g, br[bi].post);
            for (int j = 0; j < g.nF; ++j) M[bi][j / bs] += m[j];
            for (double v : M[bi]) xlogx_acc(v, HM[bi]);
        }
        int best = -1;
        double best_score = 0;
        int free = 0;
        for (int t = 0; t < c.nC; ++t) free += nu[t] < limit && !taken[t];
        // The expected information about ln F_ex of a verdict at ln F = x, over the branches.
        auto gain_at = [&](double x) {
            flow_prob(g, link, x, p);
            double score = 0;
            for (std::size_t bi = 0; bi < br.size(); ++bi) {
                const Branch& b = br[bi];
                std::fill(Pf.begin(), Pf.end(), 0.0);
                for (int i = 0; i < g.nS; ++i) {
                    const double* row = &b.post[static_cast<std::size_t>(i) * g.nF];
                    const double* prow = &p[static_cast<std::size_t>(i) * g.nF];
                    for (int j = 0; j < g.nF; ++j) Pf[j] += row[j] * prow[j];
                }
                std::fill(PB.begin(), PB.end(), 0.0);
                for (int j = 0; j < g.nF; ++j) PB[j / bs] += Pf[j];
                double pf = 0, sf = 0, sa = 0;
                for (int j = 0; j < nbins; ++j) {
                    pf += PB[j];
                    xlogx_acc(PB[j], sf);
                    xlogx_acc(std::max(0.0, M[bi][j] - PB[j]), sa);
                }
                pf = std::clamp(pf, 0.0, 1.0);
                double corr = 0;
                xlogx_acc(pf, corr);
                xlogx_acc(1 - pf, corr);
                // gain = H(M) - pf H(M | flow) - (1 - pf) H(M | arrest), with H = - sum m log m
                score += b.w * (sf + sa - corr - HM[bi]);
            }
            return score;
        };
        for (int t = 0; t < c.nC; ++t) {
            if (nu[t] >= limit || (free > 0 && taken[t])) continue;
            const double score = gain_at(cand[t]) * value[t];
            if (best < 0 || score > best_score) {
                best = t;
                best_score = score;
            }
        }
        int best_option = -1;
        double best_option_score = best_score;
        for (std::size_t o = 0; o < options.size(); ++o) {
            const ContinuationOption& q = options[o];
            if (option_taken[o] || !finite_positive(q.F) || !(q.p_decide > 0) || !(q.events > 0)) continue;
            const double score = gain_at(std::log(q.F)) * q.p_decide / q.events;
            if (score > best_option_score) {
                best_option = static_cast<int>(o);
                best_option_score = score;
            }
        }
        double x;
        if (best_option >= 0) {
            option_taken[static_cast<std::size_t>(best_option)] = 1;
            x = std::log(options[static_cast<std::size_t>(best_option)].F);
            out.push_back(options[static_cast<std::size_t>(best_option)].F);
        } else {
            taken[best] = 1;
            x = cand[best];
            out.push_back(std::exp(x));
        }
        if (chosen) chosen->push_back(best_option);
        if (n + 1 < k) {
            flow_prob(g, link, x, p);
            split(br, p, c.nB);
        }
    }
    return out;
}

// Seeds: the n-th run of the point gets splitmix64(point_seed ^ splitmix64(n)), skipping
// seeds already used at this point.
std::vector<Proposal> with_seeds(std::uint64_t point_seed, const std::vector<Trial>& trials,
                                 const std::vector<Proposal>& pending, const std::vector<double>& F,
                                 const std::vector<std::uint64_t>& unseen = {}) {
    std::vector<std::uint64_t> used(unseen);
    for (const Trial& t : trials) used.push_back(t.seed);
    for (const Proposal& p : pending) used.push_back(p.seed);
    std::sort(used.begin(), used.end());
    std::uint64_t n = static_cast<std::uint64_t>(trials.size() + pending.size() + unseen.size());
    std::vector<Proposal> out;
    for (double f : F) {
        std::uint64_t s;
        for (;; ++n) {
            s = splitmix64(point_seed ^ splitmix64(n));
            bool taken = std::binary_search(used.begin(), used.end(), s);
            for (const Proposal& o : out) taken = taken || o.seed == s;
            if (!taken) break;
        }
        ++n;
        out.push_back({f, s});
    }
    return out;
}

// The amplitudes of the next k runs from the analysis (runs in flight: pending): the bracket
// phase, bisection, or the adaptive choice on new amplitudes alone.
std::vector<double> next_amplitudes(const Analysis& an, const std::vector<Trial>& trials,
                                    const std::vector<Proposal>& pending, int k) {
    if (!an.e.bracketed) return bracket_amplitudes(an, pending, k);
    if (an.c.method == EstimatorMethod::Bisection) return bisection_amplitudes(an, pending, k);
    return adaptive_amplitudes(an, trials, pending, k);
}

// How many more runs max_runs leaves room for (it counts the runs in flight too).
long long runs_left(const Analysis& an, const std::vector<Trial>& trials, const std::vector<Proposal>& pending) {
    return static_cast<long long>(an.c.max_runs) - static_cast<long long>(trials.size()) -
           static_cast<long long>(pending.size());
}

}  // namespace

Estimate estimate(const EstimatorSettings& settings, const std::vector<Trial>& trials) {
    return analyse(settings, trials).e;
}

std::vector<Proposal> propose(const EstimatorSettings& settings, std::uint64_t point_seed,
                              const std::vector<Trial>& trials, const std::vector<Proposal>& pending, int k) {
    const Analysis an = analyse(settings, trials);
    const long long room = runs_left(an, trials, pending);
    if (an.e.done || k <= 0 || room <= 0) return {};
    k = static_cast<int>(std::min<long long>(k, room));
    return with_seeds(point_seed, trials, pending, next_amplitudes(an, trials, pending, k));
}

// One analysis: the estimate, then the round's amplitudes and continuations, then the seeds.
RoundPlan plan_round(const EstimatorSettings& settings, std::uint64_t point_seed, const std::vector<Trial>& trials,
                     const std::vector<ContinuationOption>& options, int k,
                     const std::vector<std::uint64_t>& unseen_seeds) {
    RoundPlan plan;
    const Analysis an = analyse(settings, trials);
    plan.estimate = an.e;
    if (an.e.done || k <= 0) return plan;
    const long long room = runs_left(an, trials, {});
    std::vector<double> fresh;
    if (!options.empty() && an.e.bracketed && an.c.method == EstimatorMethod::Adaptive && an.c.cost_aware) {
        // Slot by slot, a continuation or a new amplitude, whichever is worth more per event.
        std::vector<int> chosen;
        const std::vector<double> F = adaptive_amplitudes(an, trials, {}, k, options, &chosen);
        for (std::size_t n = 0; n < chosen.size(); ++n) {
            if (chosen[n] >= 0) plan.continued.push_back(chosen[n]);
            else if (static_cast<long long>(fresh.size()) < room) fresh.push_back(F[n]);
        }
    } else if (!options.empty() && an.e.flowing + an.e.arrested == 0) {
        // Nothing decided yet: a horizon too short for every run so far. New amplitudes would
        // end the same way; the runs in hand go on first (in the options' order).
        for (int i = 0; i < k && i < static_cast<int>(options.size()); ++i) plan.continued.push_back(i);
    } else if (room > 0) {  // the bracket, bisection, or information-only scoring: new runs only
        fresh = next_amplitudes(an, trials, {}, static_cast<int>(std::min<long long>(k, room)));
    }
    plan.new_runs = with_seeds(point_seed, trials, {}, fresh, unseen_seeds);
    return plan;
}

WidthPrior fit_width_prior(const EstimatorSettings& settings, const std::vector<std::vector<Trial>>& points) {
    EstimatorSettings flat = settings;
    flat.method = EstimatorMethod::Adaptive;
    flat.w_prior = WidthPrior{};
    const Config c = sanitize(flat);
    // Each bracketed point's marginal posterior of ln s under the flat prior, on the nS cells.
    std::vector<std::vector<double>> L;
    for (const std::vector<Trial>& trials : points) {
        const Analysis an = analyse(flat, trials);
        if (!an.e.bracketed) continue;
        L.push_back(marginal_s(an.g));
    }
    // The points in a canonical order: the sums do not depend on the order they came in.
    std::sort(L.begin(), L.end());
    WidthPrior best;
    if (L.empty()) return best;
    const int nS = static_cast<int>(L.front().size());
    const double range = c.ls_max - c.ls_min;
    double best_ll = -kInf;
    // Type-II maximum likelihood of (m, tau): m over the range in steps of range / 120, tau from
    // the floor up by factors 1.2 (to 20 times the floor: a prior flat in effect).
    for (int it = 0; it <= 16; ++it) {
        const double tau = kWidthPriorMinSd * std::pow(1.2, it);
        for (int im = 0; im <= 120; ++im) {
            WidthPrior w;
            w.flat = false;
            w.ln_mean = c.ls_min + range * im / 120.0;
            w.ln_sd = tau;
            w.flat_weight = 0;
            const std::vector<double> lp = width_log_prior(w, c.ls_min, c.ls_max, nS);
            double ll = 0;
            for (const std::vector<double>& m : L) {
                double e = 0;
                for (int i = 0; i < nS; ++i) e += m[i] * std::exp(lp[i]);
                ll += std::log(std::max(e, 1e-300));
            }
            if (ll > best_ll + 1e-12) {
                best_ll = ll;
                best = w;
            }
        }
    }
    best.flat_weight = kWidthPriorFlatWeight;
    best.points = static_cast<int>(L.size());
    return best;
}

double expected_runs_to_go(const EstimatorSettings& settings, const Estimate& est) {
    if (est.done) return 0;
    const int decided = est.runs - est.undecided;
    if (!est.bracketed || decided <= 0 || !(est.F_ex > 0) || !std::isfinite(est.hi) || !(settings.tolerance > 0))
        return -1;
    const double r = 0.5 * (est.hi - est.lo) / est.F_ex;
    if (!(r >= 0)) return -1;
    double more_decided = 0;
    if (r > settings.tolerance) {
        more_decided = settings.method == EstimatorMethod::Bisection
                           ? std::ceil(std::log2(r / settings.tolerance))
                           : decided * (std::pow(r / settings.tolerance, 0.75) - 1);
    } else {
        more_decided = 1;  // narrow enough, but not done: the next round decides
    }
    double more = std::ceil(more_decided * static_cast<double>(est.runs) / decided - 1e-6);  // not 1 more for a rounding error
    if (settings.max_runs > 0) more = std::min(more, static_cast<double>(std::max(0, settings.max_runs - est.runs)));
    if (settings.cpu_budget_s > 0 && est.cpu_s > 0 && est.runs > 0)
        more = std::min(more, std::ceil(std::max(0.0, settings.cpu_budget_s - est.cpu_s) / (est.cpu_s / est.runs)));
    return std::max(0.0, more);
}

}  // namespace wetsweep
