#include "engine/init.hpp"
#include "engine/hash.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace wetsweep {

namespace {
// std::mt19937_64 is specified bit for bit by the standard; the distributions are not, so the
// conversions to uniform and normal numbers are written here to keep seeds portable.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
double normal(std::mt19937_64& rng) {
    double u1;
    do u1 = uniform01(rng);
    while (u1 <= 0.0);
    const double u2 = uniform01(rng);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}
// The stream-th splitmix64 output after seed: independent generators for the lattice, the melt
// and the velocities.
std::uint64_t mix(std::uint64_t seed, std::uint64_t stream) { return splitmix64(seed + 0x9e3779b97f4a7c15ull * stream); }
}  // namespace

EngineConfig config_for(const Scene& s) {
    EngineConfig c;
    c.Lx = s.L;
    c.Ly = s.aspect * s.L;
    c.H = s.H;
    c.walls = true;
    c.g = 1.0;
    c.bridges = true;
    c.E_cb = s.E_cb;
    c.s_cb = s.s_cb;
    c.F = s.F;
    c.uniform_field = s.field == "uniform";
    c.kick_dt = s.kick_dt;
    c.nl_skin = s.nl_skin;
    c.flow_frame = s.list_frame == "flow";
    c.sample_dt = s.sample_dt;
    return c;
}

std::vector<Vec3> maxwell_velocities(std::size_t n, double T, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::vector<Vec3> v(n);
    for (auto& q : v) q = {normal(rng), normal(rng), normal(rng)};
    if (n < 2) {
        for (auto& q : v) q = {0, 0, 0};
        return v;
    }
    Vec3 mean;
    for (const auto& q : v) mean = {mean.x + q.x, mean.y + q.y, mean.z + q.z};
    mean = {mean.x / n, mean.y / n, mean.z / n};
    double sum2 = 0;
    for (auto& q : v) {
        q = {q.x - mean.x, q.y - mean.y, q.z - mean.z};
        sum2 += q.x * q.x + q.y * q.y + q.z * q.z;
    }
    const double scale = std::sqrt(3.0 * T * n / sum2);
    for (auto& q : v) q = {q.x * scale, q.y * scale, q.z * scale};
    return v;
}

void sort_spatially(std::vector<Vec3>& pos, std::vector<Vec3>& vel, double Lx, double Ly) {
    const int nx = std::max(1, static_cast<int>(Lx / 2.0)), ny = std::max(1, static_cast<int>(Ly / 2.0));
    auto column = [&](const Vec3& r) {
        const int ix = std::clamp(static_cast<int>(r.x / Lx * nx), 0, nx - 1);
        const int iy = std::clamp(static_cast<int>(r.y / Ly * ny), 0, ny - 1);
        return iy * nx + (iy % 2 ? nx - 1 - ix : ix);  // serpentine: consecutive columns touch
    };
    std::vector<std::size_t> order(pos.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        const int ca = column(pos[a]), cb = column(pos[b]);
        return ca != cb ? ca < cb : pos[a].z < pos[b].z;
    });
    std::vector<Vec3> p2(pos.size()), v2(vel.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
        p2[k] = pos[order[k]];
        v2[k] = vel[order[k]];
    }
    pos.swap(p2);
    vel.swap(v2);
}

InitialState initial_state(const Scene& s) {
    const std::size_t n = static_cast<std::size_t>(s.N);
    const double Lx = s.L, Ly = s.aspect * s.L;
    // The start region: the whole box by default (the same doubles, so the same start as
    // before start_height existed), else the box below start_height.
    const double H = s.start_height > 0.0 ? s.start_height : s.H;
    // Sites: points (i, j, k) of a grid with spacings (sx, sy, sz) and i + j + k even (FCC when
    // all three are equal). Nearest sites are at sqrt(sx^2 + sy^2), sqrt(sx^2 + sz^2),
    // sqrt(sy^2 + sz^2) and 2 sz, all kept above one diameter. The layer spacing sz is
    // chosen from a few values for the most sites: thin boxes hold more in flatter layers.
    const double gap = 1.0005;
    std::vector<Vec3> sites;
    for (int variant = 0; variant <= 8; ++variant) {
        const double sz = gap * (0.5 + variant * (std::sqrt(0.5) - 0.5) / 8.0);
        const double sxy = std::max(gap * std::sqrt(0.5), std::sqrt(gap * gap - sz * sz));
        const int nx = static_cast<int>(std::floor(Lx / sxy / 2.0)) * 2, ny = static_cast<int>(std::floor(Ly / sxy / 2.0)) * 2;
        const int nz = static_cast<int>(std::floor((H - 1.0) / sz)) + 1;
        if (nx < 2 || ny < 2) continue;
        const double sx = Lx / nx, sy = Ly / ny, dz = nz > 1 ? (H - 1.0) / (nz - 1) : 0.0;
        if (static_cast<std::size_t>(nx) * ny * nz / 2 <= sites.size()) continue;
        sites.clear();
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i)
                    if ((i + j + k) % 2 == 0) sites.push_back({(i + 0.25) * sx, (j + 0.25) * sy, 0.5 + k * dz});
    }
    if (sites.size() < n)
        throw std::invalid_argument("N = " + std::to_string(n) + " does not fit the initial lattice of " +
                                    std::to_string(sites.size()) + " sites; raise H (or start_height)");
    std::mt19937_64 rng(mix(s.seed, 0));
    for (std::size_t i = 0; i < n; ++i) {  // partial Fisher-Yates: the first n sites at random
        const std::size_t j = i + static_cast<std::size_t>(uniform01(rng) * (sites.size() - i));
        std::swap(sites[i], sites[std::min(j, sites.size() - 1)]);
    }
    sites.resize(n);

    EngineConfig melt = config_for(s);
    melt.g = 0.0;
    melt.bridges = false;
    melt.F = 0.0;
    melt.sample_dt = 0.0;
    melt.H = H;  // the melt is confined to the start region
    Engine e(melt, sites, maxwell_velocities(n, 1.0, mix(s.seed, 1)));
    const std::uint64_t target = 20 * static_cast<std::uint64_t>(n);
    while (e.counters().collisions < target && e.time() < 200.0)
        if (e.step(std::max<std::uint64_t>(n, 1000)) == 0) break;  // nothing can move

    InitialState st;
    st.pos.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) st.pos[i] = e.position(i);
    st.vel = maxwell_velocities(n, s.T0_over_Ecb * s.E_cb, mix(s.seed, 2));
    sort_spatially(st.pos, st.vel, Lx, Ly);
    return st;
}

}  // namespace wetsweep
