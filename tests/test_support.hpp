// Helpers shared by the engine tests: bitwise comparison, an independent O(N^2) check of the
// physical state, and a brute-force reference simulator of the model written from MODEL.md
// (no cells, no neighbour lists, no local clocks, no lazy invalidation) to compare the engine
// against on small systems.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "engine/scene.hpp"

namespace wetsweep::testing {

inline std::uint64_t bits(double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, sizeof u);
    return u;
}

inline double wrap_image(double d, double L) { return d - L * std::round(d / L); }

// A bed of the model's defaults (E_cb = 3/8, s_cb = 1/16, H = 1.5 h, aspect 2), sampled every
// half time unit; the scene must be valid.
inline Scene bed_scene(double L, double h, double F, std::uint64_t seed) {
    Scene s;
    s.L = L;
    s.h = h;
    s.F = F;
    s.seed = seed;
    s.sample_dt = 0.5;
    const auto err = complete_and_validate(s);
    EXPECT_TRUE(err.empty()) << (err.empty() ? "" : err.front().field + ": " + err.front().reason);
    return s;
}

// Separation j - i of two engine particles at the current time, minimum image on the periodic axes.
inline Vec3 separation(const Engine& e, std::uint32_t i, std::uint32_t j) {
    const EngineConfig& c = e.config();
    const Vec3 a = e.position(i), b = e.position(j);
    Vec3 r{wrap_image(b.x - a.x, c.Lx), wrap_image(b.y - a.y, c.Ly), b.z - a.z};
    if (!c.walls) r.z = wrap_image(r.z, c.H);
    return r;
}
inline double norm(const Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }

struct StateReport {
    std::size_t bridged_pairs = 0;
    std::size_t overlaps = 0, stretched = 0, asymmetric = 0, through_wall = 0;
    double min_r = std::numeric_limits<double>::infinity();
    double max_bridged_r = 0;
};

// Every pair by brute force, with the engine's public accessors only: no overlap, every bridged
// pair in [1, 1 + s_cb], bridge flags symmetric, every centre inside the walls.
inline StateReport inspect_state(const Engine& e, double tol = 1e-9) {
    const EngineConfig& c = e.config();
    const std::uint32_t n = static_cast<std::uint32_t>(e.size());
    std::vector<Vec3> p(n);
    for (std::uint32_t i = 0; i < n; ++i) p[i] = e.position(i);
    StateReport rep;
    for (std::uint32_t i = 0; i < n; ++i) {
        if (c.walls && (p[i].z < 0.5 - tol || p[i].z > c.H - 0.5 + tol)) ++rep.through_wall;
        for (std::uint32_t j = i + 1; j < n; ++j) {
            double dz = p[j].z - p[i].z;
            if (!c.walls) dz = wrap_image(dz, c.H);
            const Vec3 r{wrap_image(p[j].x - p[i].x, c.Lx), wrap_image(p[j].y - p[i].y, c.Ly), dz};
            const double d = norm(r);
            rep.min_r = std::min(rep.min_r, d);
            if (d < 1.0 - tol) ++rep.overlaps;
            const bool bij = e.bridged(i, j), bji = e.bridged(j, i);
            if (bij != bji) ++rep.asymmetric;
            if (bij) {
                ++rep.bridged_pairs;
                rep.max_bridged_r = std::max(rep.max_bridged_r, d);
                if (d > 1.0 + c.s_cb + tol || d < 1.0 - tol) ++rep.stretched;
            }
        }
    }
    return rep;
}

inline void expect_sound_state(const Engine& e, const std::string& where) {
    const StateReport r = inspect_state(e);
    EXPECT_EQ(r.overlaps, 0u) << where << ": min r = " << r.min_r;
    EXPECT_EQ(r.stretched, 0u) << where << ": max bridged r = " << r.max_bridged_r;
    EXPECT_EQ(r.asymmetric, 0u) << where;
    EXPECT_EQ(r.through_wall, 0u) << where;
    EXPECT_EQ(static_cast<std::int64_t>(r.bridged_pairs), e.bridges()) << where;
    const Counters& k = e.counters();
    EXPECT_EQ(e.bridges(), static_cast<std::int64_t>(k.bridges_formed) - static_cast<std::int64_t>(k.ruptures)) << where;
    EXPECT_NO_THROW(e.check_invariants()) << where;
}

// A small box for few-particle tests: periodic in all three directions, no gravity, no
// forcing, no sampling.
inline EngineConfig periodic_box(double L = 10.0, bool bridges = false) {
    EngineConfig c;
    c.Lx = c.Ly = c.H = L;
    c.walls = false;
    c.g = 0.0;
    c.bridges = bridges;
    c.F = 0.0;
    c.sample_dt = 0.0;
    return c;
}

// ---------------------------------------------------------------------------------------------
// Reference simulator: the model of MODEL.md by brute force. Each step finds the earliest event
// over all pairs and walls, moves every particle to it and applies the rule.
class Reference {
public:
    struct Count {
        std::uint64_t collisions = 0, edges = 0, ruptures = 0, formed = 0, floor = 0, ceiling = 0;
    };
    Reference(const EngineConfig& c, std::vector<Vec3> pos, std::vector<Vec3> vel)
        : c_(c), r_(std::move(pos)), v_(std::move(vel)), bond_(r_.size() * r_.size(), 0) {}

    void run(double t_stop) {
        for (;;) {
            Next nx = next_event();
            if (t_ + nx.dt > t_stop) {
                move(t_stop - t_);
                t_ = t_stop;
                return;
            }
            move(nx.dt);
            t_ += nx.dt;
            apply(nx);
        }
    }
    Vec3 position(std::size_t i) const {
        Vec3 p = r_[i];
        p.x -= c_.Lx * std::floor(p.x / c_.Lx);
        p.y -= c_.Ly * std::floor(p.y / c_.Ly);
        if (!c_.walls) p.z -= c_.H * std::floor(p.z / c_.H);
        return p;
    }
    const Vec3& velocity(std::size_t i) const { return v_[i]; }
    bool bridged(std::size_t i, std::size_t j) const { return bond_[i * r_.size() + j] != 0; }
    const Count& count() const { return n_; }
    double time() const { return t_; }
    std::size_t size() const { return r_.size(); }

private:
    enum class Kind { Contact, Edge, Floor, Ceiling, None };
    struct Next {
        double dt = std::numeric_limits<double>::infinity();
        Kind kind = Kind::None;
        std::size_t i = 0, j = 0;
    };
    Vec3 rel(std::size_t i, std::size_t j) const {
        Vec3 d = sub(r_[j], r_[i]);
        d.x = wrap_image(d.x, c_.Lx);
        d.y = wrap_image(d.y, c_.Ly);
        if (!c_.walls) d.z = wrap_image(d.z, c_.H);
        return d;
    }
    Next next_event() const {
        Next best;
        const std::size_t n = r_.size();
        const double edge = 1.0 + c_.s_cb;
        auto consider = [&](double dt, Kind k, std::size_t i, std::size_t j) {
            if (dt < best.dt) best = {std::max(dt, 0.0), k, i, j};
        };
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = i + 1; j < n; ++j) {
                const Vec3 r = rel(i, j), v = sub(v_[j], v_[i]);
                const double b = dot(r, v), vv = dot(v, v), rr = dot(r, r);
                bool contact = false;
                if (b < 0.0) {  // approaching: does the pair reach r = 1?
                    const double c = rr - 1.0, disc = b * b - vv * c;
                    if (disc >= 0.0) {
                        consider(c / (-b + std::sqrt(disc)), Kind::Contact, i, j);
                        contact = true;
                    }
                }
                if (!contact && c_.bridges && bridged(i, j) && vv > 0.0) {  // bound: reaches r = 1 + s_cb
                    const double c = edge * edge - rr, disc = std::max(0.0, b * b + vv * c);
                    consider(b > 0.0 ? c / (b + std::sqrt(disc)) : (std::sqrt(disc) - b) / vv, Kind::Edge, i, j);
                }
            }
            if (!c_.walls) continue;
            const double z = r_[i].z, w = v_[i].z, g = c_.g;
            // floor: z + w t - g t^2 / 2 = 1/2
            const double dzf = z - 0.5;
            if (g > 0.0) consider((w + std::sqrt(std::max(0.0, w * w + 2.0 * g * dzf))) / g, Kind::Floor, i, i);
            else if (w < 0.0) consider(dzf / -w, Kind::Floor, i, i);
            // ceiling: z + w t - g t^2 / 2 = H - 1/2, rising only
            const double dzc = c_.H - 0.5 - z;
            if (w > 0.0) {
                const double disc = w * w - 2.0 * g * dzc;
                if (disc >= 0.0) consider(2.0 * dzc / (w + std::sqrt(disc)), Kind::Ceiling, i, i);
            }
        }
        return best;
    }
    void move(double dt) {
        for (std::size_t i = 0; i < r_.size(); ++i) {
            r_[i].x += v_[i].x * dt;
            r_[i].y += v_[i].y * dt;
            r_[i].z += (v_[i].z - 0.5 * c_.g * dt) * dt;
            v_[i].z -= c_.g * dt;
        }
    }
    void apply(const Next& e) {
        const std::size_t i = e.i, j = e.j, n = r_.size();
        if (e.kind == Kind::Floor) {
            r_[i].z = 0.5;
            v_[i].z = std::max(std::fabs(v_[i].z), 1e-8);
            ++n_.floor;
            return;
        }
        if (e.kind == Kind::Ceiling) {
            r_[i].z = c_.H - 0.5;
            v_[i].z = -std::fabs(v_[i].z);
            ++n_.ceiling;
            return;
        }
        const Vec3 r = rel(i, j), v = sub(v_[j], v_[i]);
        const double d = norm(r);
        const Vec3 u{r.x / d, r.y / d, r.z / d};
        const double vn = dot(u, v);
        double vn_after = -vn;
        if (e.kind == Kind::Contact) {
            ++n_.collisions;
            if (c_.bridges && !bridged(i, j)) {
                bond_[i * n + j] = bond_[j * n + i] = 1;
                ++n_.formed;
            }
        } else if (vn * vn / 4.0 > c_.E_cb) {
            vn_after = std::sqrt(vn * vn - 4.0 * c_.E_cb);
            bond_[i * n + j] = bond_[j * n + i] = 0;
            ++n_.ruptures;
        } else {
            ++n_.edges;
        }
        const double half = 0.5 * (vn_after - vn);
        v_[j] = {v_[j].x + half * u.x, v_[j].y + half * u.y, v_[j].z + half * u.z};
        v_[i] = {v_[i].x - half * u.x, v_[i].y - half * u.y, v_[i].z - half * u.z};
    }

    EngineConfig c_;
    std::vector<Vec3> r_, v_;
    std::vector<char> bond_;
    Count n_;
    double t_ = 0;
};

}  // namespace wetsweep::testing
