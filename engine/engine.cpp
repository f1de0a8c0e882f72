#include "engine/engine.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "engine/geometry.hpp"
#include "engine/pair_rules.hpp"
#include "engine/predict_pairs.hpp"

namespace wetsweep {

namespace {
constexpr std::uint32_t kBridgedBit = 0x80000000u;
constexpr std::uint32_t kIdMask = 0x7fffffffu;
constexpr std::uint32_t kNoPartner = 0xffffffffu;
constexpr std::uint32_t kExpiry = 0xfffffffeu;  // partner of a Rebuild event: the list expired (flow frame)
constexpr double kTwoPi = 6.283185307179586476925;
constexpr double kPi = 3.14159265358979323846;
// A particle that meets the floor with a normal speed below this leaves it at this speed.
// Exact elastic dynamics would let a particle at rest on the floor bounce infinitely often in
// zero time; this replaces that limit by bounces of period 2e-8. Its kinetic energy, 5e-17,
// is below the roundoff of the particle's potential energy (z = 1/2 has an ulp of 1.1e-16),
// and it only arises for a particle that really sits on the floor, as in a resting column.
constexpr double kFloorRestSpeed = 1e-8;
constexpr double kEdgeRestSpeed = 1e-8;  // the same at a bridge edge under forcing (pair_event)
// The flow frame's list regions (engine/README.md, "A list frame that moves with the flow"):
// their angle, and how each list's region changes from the previous one's: larger after the
// particle left its region, smaller after its list expired. The steps settle where expiries are
// about a fifth as frequent as exits (ln 1.02 / ln(1 / 0.9)); measured on flowing and settled
// beds at L = 20 and 50 against steps of 1.1 and 0.9 and of 1.05 and 0.8.
constexpr double kFrameRegionTheta = 25.0;
constexpr double kFrameGrow = 1.02, kFrameShrink = 0.9;

void fail(const std::string& what) { throw std::logic_error("invariant broken: " + what); }
}  // namespace

// ---------------------------------------------------------------------------------------------
// Setup

Engine::Engine(const EngineConfig& cfg, const std::vector<Vec3>& pos, const std::vector<Vec3>& vel)
    : cfg_(cfg) {
    if (pos.size() != vel.size()) throw std::invalid_argument("positions and velocities differ in number");
    if (pos.size() >= kIdMask) throw std::invalid_argument("too many particles");
    setup_derived();
    const std::size_t n = pos.size();
    p_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        Particle& q = p_[i];
        q.x = pos[i].x - cfg_.Lx * std::floor(pos[i].x / cfg_.Lx);
        q.y = pos[i].y - cfg_.Ly * std::floor(pos[i].y / cfg_.Ly);
        q.z = cfg_.walls ? pos[i].z : pos[i].z - cfg_.H * std::floor(pos[i].z / cfg_.H);
        if (q.x >= cfg_.Lx) q.x = 0;  // floor() roundoff at the upper edge
        if (q.y >= cfg_.Ly) q.y = 0;
        q.t = 0;
        q.vx = vel[i].x;
        q.vy = vel[i].y;
        q.vz = vel[i].z;
        q.count = 0;
        q.pad = 0;
    }
    ev_.assign(n, Event{EventKind::None, kNoPartner, 0});
    // The first kick instant is t = 0 (a half kick); the state is unkicked until then.
    kick_force_.assign(n, 0.0);
    covered_until_ = 0;
    kick_index_ = 0;
    next_kick_t_ = cfg_.F != 0.0 ? 0.0 : geom::kNever;
    build_cells_and_lists();
    queue_.build(std::vector<double>(n, geom::kNever));
    for (std::uint32_t i = 0; i < n; ++i) predict(i);
    const Sample s0 = measure();
    energy0_ = s0.kinetic + s0.potential;
    next_sample_ = 0;
    last_sample_t_ = 0;
}

void Engine::setup_derived() {
    const EngineConfig& c = cfg_;
    if (!(c.Lx > 0 && c.Ly > 0 && c.H > 0)) throw std::invalid_argument("box sides must be > 0");
    const predict::Simd simd = predict::simd_from_environment();
    pair_loops_ = predict::pair_loops(simd);
    simd_ = predict::simd_name(simd);
    hLx_ = 0.5 * c.Lx;
    hLy_ = 0.5 * c.Ly;
    hLz_ = 0.5 * c.H;
    zf_ = 0.5;
    zc_ = c.H - 0.5;
    r_int_ = c.bridges ? 1.0 + c.s_cb : 1.0;
    edge2_ = (1.0 + c.s_cb) * (1.0 + c.s_cb);
    const double rnl = r_int_ + c.nl_skin;
    rnl2_ = rnl * rnl;
    // Each particle may wander inside a vertical cylinder of radius r and half-height h around
    // its list centre (an exact quadratic exit time even under gravity) with r^2 + h^2 =
    // (nl_skin / 2)^2, so two particles inside their regions close in by at most nl_skin. The
    // cylinder is flat (theta = 20 degrees: r = (nl_skin / 2) cos theta, h = (nl_skin / 2) sin
    // theta) because a flowing bed leaves its regions mostly sideways and a settled bed hardly
    // at all: 8% less CPU per event on a flowing bed at L = 20, 13% at L = 50, 4.5% more on the
    // settled reference (engine/README.md, "The list region's shape"; engine version 3).
    // Without gravity the region is simply a sphere of radius nl_skin / 2.
    // In the flow frame each list chooses its own region's radius (frame_take_centre), at the
    // angle kFrameRegionTheta.
    frame_on_ = c.flow_frame && c.F != 0.0;
    constexpr double kRegionTheta = 20.0 * kPi / 180.0;
    region_r_ = 0.5 * c.nl_skin * std::cos(kRegionTheta);
    region_r2_xy_ = region_r_ * region_r_;
    region_h_ = 0.5 * c.nl_skin * std::sin(kRegionTheta);
    region_r2_ = 0.25 * c.nl_skin * c.nl_skin;
    frame_cos_theta_ = std::cos(kFrameRegionTheta * kPi / 180.0);
    frame_sin_theta_ = std::sin(kFrameRegionTheta * kPi / 180.0);

    kwave_ = kTwoPi / c.Lx;
    ncx_ = geom::cells_along(c.Lx, rnl);
    ncy_ = geom::cells_along(c.Ly, rnl);
    ncz_ = std::max(1, geom::cells_along(c.H, rnl));
    if (ncx_ < 3 || ncy_ < 3 || (!c.walls && ncz_ < 3))
        throw std::invalid_argument("box too small for the cell list: each periodic side must be >= 3 (r_int + nl_skin)");
    csx_ = c.Lx / ncx_;
    csy_ = c.Ly / ncy_;
    csz_ = c.H / ncz_;
    nbx_ = c.profile_bins_x > 0 ? c.profile_bins_x : std::max(4, static_cast<int>(std::lround(c.Lx)));
    nbz_ = std::max(1, static_cast<int>(std::ceil(c.H / c.profile_dz)));
}

std::uint32_t Engine::cell_index(double x, double y, double z) const {
    int ix = static_cast<int>(x / csx_), iy = static_cast<int>(y / csy_), iz = static_cast<int>(z / csz_);
    ix = std::clamp(ix, 0, ncx_ - 1);
    iy = std::clamp(iy, 0, ncy_ - 1);
    iz = std::clamp(iz, 0, ncz_ - 1);
    return static_cast<std::uint32_t>((iz * ncy_ + iy) * ncx_ + ix);
}

void Engine::cell_insert(std::uint32_t i, std::uint32_t c) {
    cell_of_[i] = c;
    cell_prev_[i] = -1;
    cell_next_[i] = cell_head_[c];
    if (cell_head_[c] >= 0) cell_prev_[cell_head_[c]] = static_cast<std::int32_t>(i);
    cell_head_[c] = static_cast<std::int32_t>(i);
}

void Engine::cell_erase(std::uint32_t i) {
    const std::uint32_t c = cell_of_[i];
    if (cell_prev_[i] >= 0) cell_next_[cell_prev_[i]] = cell_next_[i];
    else cell_head_[c] = cell_next_[i];
    if (cell_next_[i] >= 0) cell_prev_[cell_next_[i]] = cell_prev_[i];
}

Vec3 Engine::separation(const Vec3& from, const Vec3& to) const {
    return {geom::min_image(to.x - from.x, cfg_.Lx, hLx_), geom::min_image(to.y - from.y, cfg_.Ly, hLy_),
            cfg_.walls ? to.z - from.z : geom::min_image(to.z - from.z, cfg_.H, hLz_)};
}

// The cells around a list centre c in cell `cell`: the three columns along x and rows along y
// (wrapped without divisions: every side has >= 3 cells where it is periodic), the layers along
// z (fewer at the walls), and the squared distance from c to each of them per axis (lower
// neighbour, own cell, upper neighbour): a cell farther than the list radius holds no centre
// that could pass the distance test, so it is not scanned (a corner cell is out for about half
// of the centres). The gaps are shrunk by 1e-9 so that a centre the cell index rounded into a
// cell is never skipped.
struct Engine::CellWindow {
    int ix, iy, iz;
    int xs[3], ys[3], zs[3], nzs;
    double gx[3], gy[3], gz[3];
};

Engine::CellWindow Engine::cell_window(const Vec3& c, std::uint32_t cell) const {
    CellWindow w{};
    const int nx = ncx_, ny = ncy_, nz = ncz_;
    w.ix = static_cast<int>(cell % static_cast<std::uint32_t>(nx));
    w.iy = static_cast<int>((cell / static_cast<std::uint32_t>(nx)) % static_cast<std::uint32_t>(ny));
    w.iz = static_cast<int>(cell / (static_cast<std::uint32_t>(nx) * static_cast<std::uint32_t>(ny)));
    auto wrap = [](int j, int n) { return j < 0 ? j + n : (j >= n ? j - n : j); };
    w.xs[0] = wrap(w.ix - 1, nx);
    w.xs[1] = w.ix;
    w.xs[2] = wrap(w.ix + 1, nx);
    w.ys[0] = wrap(w.iy - 1, ny);
    w.ys[1] = w.iy;
    w.ys[2] = wrap(w.iy + 1, ny);
    auto gaps = [](double u, double side, double out[3]) {
        const double lo = std::max(0.0, u - 1e-9), hi = std::max(0.0, side - u - 1e-9);
        out[0] = lo * lo;
        out[1] = 0.0;
        out[2] = hi * hi;
    };
    double gz3[3];
    gaps(c.x - w.ix * csx_, csx_, w.gx);
    gaps(c.y - w.iy * csy_, csy_, w.gy);
    gaps(c.z - w.iz * csz_, csz_, gz3);
    w.nzs = 0;
    for (int dz = -1; dz <= 1; ++dz) {
        const int jz = w.iz + dz;
        if (cfg_.walls && (jz < 0 || jz >= nz)) continue;
        w.gz[w.nzs] = gz3[dz + 1];
        w.zs[w.nzs++] = cfg_.walls ? jz : wrap(jz, nz);
    }
    return w;
}

// Calls f(k) for every particle k != i whose list centre lies within the list radius of i's,
// scanning the 27 cells (fewer at the walls) around i's cell, in the order dz, dy, dx.
template <class F>
void Engine::for_centres_near(std::uint32_t i, F&& f) const {
    const Vec3 c = centre_[i];
    const CellWindow w = cell_window(c, cell_of_[i]);
    const int ny = ncy_, nx = ncx_;
    const int* xs = w.xs;
    const int* ys = w.ys;
    const int* zs = w.zs;
    const int nzs = w.nzs;
    const double* gx = w.gx;
    const double* gy = w.gy;
    const double* gz = w.gz;
    const bool walls = cfg_.walls;
    const double Lx = cfg_.Lx, hLx = hLx_, Ly = cfg_.Ly, hLy = hLy_, Lz = cfg_.H, hLz = hLz_, rnl2 = rnl2_;
    const Vec3* C = centre_.data();
    const std::int32_t* head = cell_head_.data();
    const std::int32_t* next = cell_next_.data();
    for (int a = 0; a < nzs; ++a)
        for (int b = 0; b < 3; ++b) {
            const double gzy = gz[a] + gy[b];
            if (gzy >= rnl2) continue;
            const int row = (zs[a] * ny + ys[b]) * nx;
            for (int d = 0; d < 3; ++d) {
                if (gzy + gx[d] >= rnl2) continue;
                for (std::int32_t k = head[row + xs[d]]; k >= 0; k = next[k]) {
                    if (static_cast<std::uint32_t>(k) == i) continue;
                    const Vec3& o = C[k];
                    const double dx = geom::min_image(o.x - c.x, Lx, hLx);
                    const double dy = geom::min_image(o.y - c.y, Ly, hLy);
                    const double dz = walls ? o.z - c.z : geom::min_image(o.z - c.z, Lz, hLz);
                    if (dx * dx + dy * dy + dz * dz < rnl2) f(static_cast<std::uint32_t>(k));
                }
            }
        }
}

// The same in the flow frame. Centres are kept, and put in cells, where they were at the
// frame's last refit (frame_t_); since then each has moved along y at its frame velocity, which
// in a column of cells lies within [col_umin_, col_umax_] (the frame's cosine over the
// column's width). So for each neighbouring column the rows scanned are those whose centres
// can now be within the list radius: the window along y widens only by the spread of the
// frame's velocity across one column (the centre of mass's motion cancels), and each candidate
// is taken where it is now.
template <class F>
void Engine::for_moving_centres_near(std::uint32_t i, F&& f) const {
    const Vec3 s = centre_[i];
    const double dt = now_ - frame_t_;
    const double yc = s.y + static_cast<double>(frame_v_[i]) * dt;  // i's centre now
    const CellWindow w = cell_window(s, cell_of_[i]);  // its rows along y are not used
    const int nx = ncx_, ny = ncy_;
    const int* xs = w.xs;
    const int* zs = w.zs;
    const int nzs = w.nzs;
    const double* gx = w.gx;
    const double* gz = w.gz;
    const bool walls = cfg_.walls;
    const double Lx = cfg_.Lx, hLx = hLx_, Ly = cfg_.Ly, hLy = hLy_, Lz = cfg_.H, hLz = hLz_, rnl2 = rnl2_;
    const double rnl = r_int_ + cfg_.nl_skin, csy = csy_;
    const Vec3* C = centre_.data();
    const float* V = frame_v_.data();
    const std::int32_t* head = cell_head_.data();
    const std::int32_t* next = cell_next_.data();
    // per column: the frame's velocity range, and the rows (unwrapped) its candidates can be in
    double umin[3], umax[3];
    int rlo = 0, rhi = -1;
    for (int d = 0; d < 3; ++d) {
        umin[d] = col_umin_[xs[d]];
        umax[d] = col_umax_[xs[d]];
        const int lo = static_cast<int>(std::floor((yc - rnl - umax[d] * dt - 1e-9) / csy));
        const int hi = static_cast<int>(std::floor((yc + rnl - umin[d] * dt + 1e-9) / csy));
        rlo = d == 0 ? lo : std::min(rlo, lo);
        rhi = d == 0 ? hi : std::max(rhi, hi);
    }
    const bool whole = rhi - rlo + 1 >= ny;  // a box a few cells long along y: every row once
    if (whole) {
        rlo = 0;
        rhi = ny - 1;
    }
    for (int a = 0; a < nzs; ++a)
        for (int r = rlo; r <= rhi; ++r) {
            const int row = (zs[a] * ny + (whole ? r : ((r % ny) + ny) % ny)) * nx;
            for (int d = 0; d < 3; ++d) {
                // the row's centres in this column are now within [r csy + umin dt, (r + 1) csy + umax dt)
                double g = whole ? 0.0 : std::max({0.0, r * csy + umin[d] * dt - yc, yc - ((r + 1) * csy + umax[d] * dt)});
                g = std::max(0.0, g - 1e-9);
                if (gz[a] + gx[d] + g * g >= rnl2) continue;
                for (std::int32_t k = head[row + xs[d]]; k >= 0; k = next[k]) {
                    if (static_cast<std::uint32_t>(k) == i) continue;
                    const Vec3& o = C[k];
                    const double dx = geom::min_image(o.x - s.x, Lx, hLx);
                    const double dy = geom::min_image(o.y + static_cast<double>(V[k]) * dt - yc, Ly, hLy);
                    const double dz = walls ? o.z - s.z : geom::min_image(o.z - s.z, Lz, hLz);
                    if (dx * dx + dy * dy + dz * dz < rnl2) f(static_cast<std::uint32_t>(k));
                }
            }
        }
}

void Engine::build_cells_and_lists() {
    const std::size_t n = p_.size();
    centre_.resize(n);
    cell_head_.assign(static_cast<std::size_t>(ncx_) * ncy_ * ncz_, -1);
    cell_next_.assign(n, -1);
    cell_prev_.assign(n, -1);
    cell_of_.assign(n, 0);
    for (std::uint32_t i = 0; i < n; ++i) {
        centre_[i] = {p_[i].x, p_[i].y, p_[i].z};
        cell_insert(i, cell_index(p_[i].x, p_[i].y, p_[i].z));
    }
    nl_cap_ = 32;
    nl_len_.assign(n, 0);
    nl_bonds_.assign(n, 0);
    mark_.assign(n, 0);
    epoch_ = 0;
    std::vector<std::vector<std::uint32_t>> lists(n);
    std::uint32_t longest = 0;
    if (frame_on_) {  // at the start the frame is at rest (V0 = U = 0 until the first kick)
        frame_v_.assign(n, 0.0f);
        frame_cos_.assign(n, 0.0);
        strain_due_.assign(n, 0.0);
        frame_rho_.assign(n, 0.0f);
        set_column_speeds();
        for (std::uint32_t i = 0; i < n; ++i) frame_take_centre(i, false);
    }
    for (std::uint32_t i = 0; i < n; ++i) {
        for_centres_near(i, [&](std::uint32_t k) { lists[i].push_back(k); });
        longest = std::max<std::uint32_t>(longest, static_cast<std::uint32_t>(lists[i].size()));
    }
    while (nl_cap_ < longest + 8) nl_cap_ *= 2;
    nl_.assign(n * nl_cap_, 0);
    for (std::uint32_t i = 0; i < n; ++i) {
        std::copy(lists[i].begin(), lists[i].end(), nl_.begin() + static_cast<std::ptrdiff_t>(i) * nl_cap_);
        nl_len_[i] = static_cast<std::uint32_t>(lists[i].size());
    }
    scratch_old_.reserve(nl_cap_);
    scratch_new_.reserve(nl_cap_);
}

void Engine::grow_lists() {
    const std::uint32_t cap = nl_cap_ * 2;
    std::vector<std::uint32_t> grown(p_.size() * cap, 0);
    for (std::size_t i = 0; i < p_.size(); ++i)
        std::copy_n(nl_.begin() + static_cast<std::ptrdiff_t>(i * nl_cap_), nl_len_[i],
                    grown.begin() + static_cast<std::ptrdiff_t>(i * cap));
    nl_.swap(grown);
    nl_cap_ = cap;
    ++ctr_.list_growths;
}

void Engine::list_append(std::uint32_t owner, std::uint32_t entry) {
    if (nl_len_[owner] == nl_cap_) grow_lists();
    nl_[static_cast<std::size_t>(owner) * nl_cap_ + nl_len_[owner]++] = entry;
}

// Removes an unbridged partner (bridged ones are never dropped), keeping bonds in front.
void Engine::list_remove(std::uint32_t owner, std::uint32_t j) {
    std::uint32_t* l = &nl_[static_cast<std::size_t>(owner) * nl_cap_];
    const std::uint32_t n = nl_len_[owner];
    for (std::uint32_t k = nl_bonds_[owner]; k < n; ++k)
        if (l[k] == j) {
            l[k] = l[n - 1];
            --nl_len_[owner];
            return;
        }
}

// Bridged partners sit at the front of each list (nl_bonds_ of them): the bond array of the
// particle, so prediction loops over bonds and plain neighbours separately.
void Engine::set_bridge(std::uint32_t i, std::uint32_t j, bool on) {
    auto flip = [&](std::uint32_t a, std::uint32_t b) {
        std::uint32_t* l = &nl_[static_cast<std::size_t>(a) * nl_cap_];
        for (std::uint32_t k = 0; k < nl_len_[a]; ++k)
            if ((l[k] & kIdMask) == b) {
                const std::uint32_t to = on ? nl_bonds_[a]++ : --nl_bonds_[a];
                l[k] = l[to];
                l[to] = on ? (b | kBridgedBit) : b;
                return;
            }
        fail("bridged pair missing from a neighbour list");
    };
    flip(i, j);
    flip(j, i);
}

bool Engine::bridged(std::uint32_t i, std::uint32_t j) const {
    const std::uint32_t* l = &nl_[static_cast<std::size_t>(i) * nl_cap_];
    for (std::uint32_t k = 0; k < nl_len_[i]; ++k)
        if ((l[k] & kIdMask) == j) return (l[k] & kBridgedBit) != 0;
    return false;
}

// ---------------------------------------------------------------------------------------------
// Free flight: a particle is brought to the current time only when an event touches it.

void Engine::advance(std::uint32_t i) {
    Particle& q = p_[i];
    const double dt = now_ - q.t;
    if (dt == 0.0) return;
    q.x += q.vx * dt;
    q.y += q.vy * dt;
    q.z += (q.vz - 0.5 * cfg_.g * dt) * dt;
    q.vz -= cfg_.g * dt;
    q.t = now_;
    if (q.x >= cfg_.Lx) q.x -= cfg_.Lx;
    else if (q.x < 0.0) q.x += cfg_.Lx;
    if (q.y >= cfg_.Ly) q.y -= cfg_.Ly;
    else if (q.y < 0.0) q.y += cfg_.Ly;
    if (!cfg_.walls) {
        if (q.z >= cfg_.H) q.z -= cfg_.H;
        else if (q.z < 0.0) q.z += cfg_.H;
    }
}

Vec3 Engine::position(std::uint32_t i) const {
    const Particle& q = p_[i];
    const double dt = now_ - q.t;
    Vec3 r{q.x + q.vx * dt, q.y + q.vy * dt, q.z + (q.vz - 0.5 * cfg_.g * dt) * dt};
    r.x -= cfg_.Lx * std::floor(r.x / cfg_.Lx);
    r.y -= cfg_.Ly * std::floor(r.y / cfg_.Ly);
    if (!cfg_.walls) r.z -= cfg_.H * std::floor(r.z / cfg_.H);
    return r;
}

Vec3 Engine::velocity(std::uint32_t i) const {
    const Particle& q = p_[i];
    return {q.vx, q.vy - vy_offset(i), q.vz - cfg_.g * (now_ - q.t)};
}

// ---------------------------------------------------------------------------------------------
// Prediction: the one place where a particle's next event is chosen. i must be at now_.

double Engine::predict_time(std::uint32_t i) {
    const Particle& a = p_[i];
    const double g = cfg_.g;
    // Nothing beyond the next kick instant needs predicting: the kick predicts every particle
    // anew. The horizon lets the pair loops reject most neighbours early.
    double best = next_kick_t_ - now_;
    EventKind kind = EventKind::None;
    std::uint32_t partner = kNoPartner;
    bool expires = false;  // the rebuild, if it comes first, is the list's expiry
    {   // large beds: the neighbours' records are rarely in cache; ask for all of them now,
        // while the region and wall times are computed (reads only: results unchanged)
        const std::uint32_t* l = &nl_[static_cast<std::size_t>(i) * nl_cap_];
        const Particle* P = p_.data();
        for (std::uint32_t k = 0, n = nl_len_[i]; k < n; ++k) __builtin_prefetch(&P[l[k] & kIdMask]);
    }

    {   // leaving the neighbour-list region around the list centre
        const Vec3& c = centre_[i];
        double cy = c.y, vy = a.vy;  // the flow frame: where the centre is now, and i's speed relative to it
        double r2 = region_r2_, r2xy = region_r2_xy_, hz = region_h_;
        if (frame_on_) {
            const double vf = frame_v_[i];
            cy += vf * (now_ - frame_t_);
            vy -= vf;
            const double rho = frame_rho_[i], rxy = rho * frame_cos_theta_;
            r2 = rho * rho;
            r2xy = rxy * rxy;
            hz = rho * frame_sin_theta_;
        }
        const double dx = geom::min_image(a.x - c.x, cfg_.Lx, hLx_);
        const double dy = geom::min_image(a.y - cy, cfg_.Ly, hLy_);
        const double dz = cfg_.walls ? a.z - c.z : geom::min_image(a.z - c.z, cfg_.H, hLz_);
        double t;
        if (g == 0.0) {  // straight flight: a sphere of radius nl_skin / 2, one quadratic
            t = geom::exit_time(dx * dx + dy * dy + dz * dz, dx * a.vx + dy * vy + dz * a.vz,
                                a.vx * a.vx + vy * vy + a.vz * a.vz, r2);
        } else {
            t = geom::exit_time(dx * dx + dy * dy, dx * a.vx + dy * vy, a.vx * a.vx + vy * vy, r2xy);
            const double tz = geom::leave_slab_time(dz, a.vz, g, hz);
            if (tz < t) t = tz;
        }
        if (frame_on_ && frame_u_ != 0.0) {  // the list expires when the frame's strain uses up its margin
            const double left = strain_due_[i] - strain_now();
            const double te = left > 0.0 ? left / std::fabs(frame_u_) : 0.0;
            if (te < t) {
                t = te;
                expires = true;
            }
        }
        if (t < best) {
            best = t;
            kind = EventKind::Rebuild;
        }
    }
    if (cfg_.walls) {
        const double tf = geom::floor_time(a.z, a.vz, g, zf_);
        if (tf < best) {
            best = tf;
            kind = EventKind::Floor;
        }
        const double tc = geom::ceiling_time(a.z, a.vz, g, zc_);
        if (tc < best) {
            best = tc;
            kind = EventKind::Ceiling;
        }
    }

    // The pairs (predict_pairs.hpp): AVX2, SSE2 or the portable lanes, the same result bit for bit.
    static_assert(sizeof(Particle) == lanes::kRecordDoubles * sizeof(double) && offsetof(Particle, x) == 0 &&
                      offsetof(Particle, y) == 8 && offsetof(Particle, z) == 16 && offsetof(Particle, t) == 24 &&
                      offsetof(Particle, vx) == 32 && offsetof(Particle, vy) == 40 && offsetof(Particle, vz) == 48,
                  "the pair loops read particle records as x y z t vx vy vz and a counter");
    static_assert(predict::kContact == static_cast<std::uint32_t>(EventKind::Contact) &&
                      predict::kEdge == static_cast<std::uint32_t>(EventKind::Edge) && predict::kIdMask == kIdMask,
                  "pair loop codes");
    const predict::Frame f{&p_.data()->x, &nl_[static_cast<std::size_t>(i) * nl_cap_], nl_bonds_[i], nl_len_[i],
                           now_, g, cfg_.Lx, hLx_, cfg_.Ly, hLy_, cfg_.H, hLz_, !cfg_.walls, edge2_,
                           a.x, a.y, a.z, a.vx, a.vy, a.vz};
    predict::Choice c{best, static_cast<std::uint32_t>(kind), partner};
    pair_loops_(f, c);
    best = c.best;
    kind = static_cast<EventKind>(c.kind);
    partner = c.partner;
    if (kind == EventKind::Rebuild && expires) partner = kExpiry;
    ev_[i] = Event{kind, partner, kind != EventKind::Rebuild && partner != kNoPartner ? p_[partner].count : 0};
    // no event before the kick instant: its exact time, so that the kick comes first
    return kind == EventKind::None ? next_kick_t_ : now_ + best;
}

// ---------------------------------------------------------------------------------------------
// Event processing

void Engine::process_next() {
    const std::uint32_t i = queue_.top().id;
    const double t = queue_.top().t;
    // Events at one instant are legitimate, but not without end: a closed ring of exactly
    // touching spheres (a Newton's cradle bent round a periodic side) passes a roundoff-sized
    // pulse round for ever in zero time. That state has no hard-sphere evolution; say so.
    if (t == now_) {
        if (++same_instant_ > 100 * p_.size() + 100000)
            throw std::runtime_error("zero-time event loop at t = " + std::to_string(t) +
                                     ": events keep coming without time advancing (a closed chain of exactly "
                                     "touching spheres has no hard-sphere evolution)");
    } else {
        same_instant_ = 0;
    }
    now_ = t;
    const Event e = ev_[i];
    switch (e.kind) {
        case EventKind::Contact:
        case EventKind::Edge: pair_event(i, e); break;
        case EventKind::Floor: wall_event(i, true); break;
        case EventKind::Ceiling: wall_event(i, false); break;
        case EventKind::Rebuild:
            advance(i);
            rebuild_list(i, e.partner == kExpiry);
            predict(i);
            break;
        case EventKind::None: throw std::logic_error("event queue holds a particle with no event");
    }
    {   // the next event's particle, its event and its list: wanted first thing next time
        const std::uint32_t k = queue_.top().id;
        __builtin_prefetch(&p_[k]);
        __builtin_prefetch(&ev_[k]);
        __builtin_prefetch(&nl_[static_cast<std::size_t>(k) * nl_cap_]);
    }
    if (cfg_.check_every != 0 && ++since_check_ >= cfg_.check_every) {
        since_check_ = 0;
        check_invariants();
    }
}

void Engine::pair_event(std::uint32_t i, const Event& e) {
    const std::uint32_t j = e.partner;
    advance(i);
    if (p_[j].count != e.partner_count) {  // the partner moved on since: lazy invalidation
        ++ctr_.stale;
        predict(i);
        return;
    }
    advance(j);
    Particle& a = p_[i];
    Particle& b = p_[j];
    const Vec3 r = separation({a.x, a.y, a.z}, {b.x, b.y, b.z});
    const double rx = r.x, ry = r.y, rz = r.z;
    const double vx = b.vx - a.vx, vy = b.vy - a.vy, vz = b.vz - a.vz;
    // The rules act on the velocities of the moment, not on the kicked ones: the last impulses
    // hold the force up to covered_until_, so the true relative v_y is vy - dd (see MODEL.md,
    // "Forcing"). Particles at the same x (or a uniform field) have dd = 0 exactly.
    const double dd = vy_offset(j) - vy_offset(i);
    const double vy_now = vy - dd;
    // Positions drift with the kicked velocities, so the outcome must also turn the drifting
    // pair the right way (apart after a contact, inward after a reflection), keeping at least
    // half the true normal speed. When the offset is comparable to the normal speed it may
    // not; the rule then acts on the kicked velocities.
    auto normal_after = [&](const rules::Kick& k) { return rx * (vx + 2 * k.dx) + ry * (vy + 2 * k.dy) + rz * (vz + 2 * k.dz); };
    const double vn_now = rx * vx + ry * vy_now + rz * vz;
    rules::Kick dv;
    bool synced = false;
    if (e.kind == EventKind::Contact) {
        if (dd != 0.0 && vn_now < 0.0) {
            dv = rules::contact(rx, ry, rz, vx, vy_now, vz);
            synced = normal_after(dv) > -0.5 * vn_now;  // the true outcome is -vn_now
        }
        if (!synced) dv = rules::contact(rx, ry, rz, vx, vy, vz);
        ++ctr_.collisions;
        if (cfg_.bridges && !bridged(i, j)) {
            set_bridge(i, j, true);
            ++bridges_;
            ++ctr_.bridges_formed;
        }
    } else {
        rules::EdgeOutcome out{};
        if (dd != 0.0 && vn_now > 0.0) {
            out = rules::edge(rx, ry, rz, vx, vy_now, vz, edge2_, cfg_.E_cb);
            const double true_after = vn_now + 2 * (rx * out.kick.dx + ry * out.kick.dy + rz * out.kick.dz);
            synced = out.ruptured || normal_after(out.kick) < 0.5 * true_after;
        }
        if (!synced) out = rules::edge(rx, ry, rz, vx, vy, vz, edge2_, cfg_.E_cb);
        dv = out.kick;
        // Edge rest speed, as at the floor: a differential force can hold a bridged pair at
        // full stretch, where exact dynamics would reflect it infinitely often in finite time
        // (and roundoff can leave it there with no normal speed at all). A reflected pair
        // leaves the edge inward at least at kEdgeRestSpeed; the energy this may add, below
        // 1e-16, is not booked. Without forcing nothing holds a pair there: rule unchanged.
        if (!out.ruptured && cfg_.F != 0.0) {
            const double r = std::sqrt(rx * rx + ry * ry + rz * rz);
            const double un = normal_after(dv) / r;
            if (un > -kEdgeRestSpeed) {
                const double half = 0.5 * (-kEdgeRestSpeed - un) / r;
                dv = {dv.dx + half * rx, dv.dy + half * ry, dv.dz + half * rz};
            }
        }
        if (out.ruptured) {
            set_bridge(i, j, false);
            --bridges_;
            ++ctr_.ruptures;
        } else {
            ++ctr_.edge_reflections;
        }
    }
    b.vx += dv.dx;
    b.vy += dv.dy;
    b.vz += dv.dz;
    a.vx -= dv.dx;
    a.vy -= dv.dy;
    a.vz -= dv.dz;
    // The kicked kinetic energy changed by dd dv_y more than the true one: work of the forcing.
    if (synced) work_ += static_cast<long double>(dd * dv.dy);
    ++a.count;
    ++b.count;
    predict(i);
    predict(j);
}

void Engine::wall_event(std::uint32_t i, bool floor) {
    advance(i);
    Particle& a = p_[i];
    // The position is left as the flight put it (within roundoff of the plane): every wall
    // time aims at the plane itself, so the roundoff cannot accumulate into a drift, and
    // particles that reach the wall together stay exactly level (moving one of them onto the
    // plane would tilt a row of touching spheres by an ulp and start contacts among them).
    if (floor) {
        const double out = std::max(std::fabs(a.vz), kFloorRestSpeed);
        floor_impulse_ += out + std::fabs(a.vz);
        a.vz = out;
        ++ctr_.floor_hits;
    } else {
        ceiling_impulse_ += 2.0 * std::fabs(a.vz);
        a.vz = -std::fabs(a.vz);
        ++ctr_.ceiling_hits;
    }
    ++a.count;
    predict(i);
}

double Engine::vy_offset(std::uint32_t i) const { return (covered_until_ - now_) * kick_force_[i]; }

void Engine::kick_all() {
    const std::size_t n = p_.size();
    now_ = next_kick_t_;
    const double w = kick_index_ == 0 ? 0.5 * cfg_.kick_dt : cfg_.kick_dt;
    long double work = 0;
    FrameSums sums;  // the flow frame's fit
    for (std::uint32_t i = 0; i < n; ++i) {
        advance(i);
        Particle& a = p_[i];
        const double cos_kx = cfg_.uniform_field && !frame_on_ ? 0.0 : std::cos(kwave_ * a.x);
        const double f = cfg_.uniform_field ? cfg_.F : cfg_.F * cos_kx;
        const double vy_new = a.vy + f * w;
        work += 0.5L * (static_cast<long double>(vy_new) * vy_new - static_cast<long double>(a.vy) * a.vy);
        a.vy = vy_new;
        kick_force_[i] = f;
        ++a.count;
        if (frame_on_) {
            const long double vy_l = vy_new, c_l = cos_kx;
            sums.vy += vy_l;
            sums.vy_cos += vy_l * c_l;
            sums.cos += c_l;
        }
    }
    work_ += work;
    if (frame_on_) frame_refit(sums);
    covered_until_ = now_ + 0.5 * cfg_.kick_dt;
    ++kick_index_;
    next_kick_t_ = static_cast<double>(kick_index_) * cfg_.kick_dt;
    ctr_.kicks += n;
    ++ctr_.kick_instants;
    // Every velocity changed: predict all and rebuild the queue in one O(N) pass.
    keys_.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) keys_[i] = predict_time(i);
    queue_.build(keys_);
}

// The flow frame at a kick instant: every centre brought to now, the frame fitted anew to the
// kicked velocities (the same mode as the forcing, plus the centre of mass, which a bed
// sliding as one block needs), and every centre put in the cell where it now is. Any frame
// would be exact; this one follows the flow so that particles stay long inside their regions.
void Engine::frame_refit(const FrameSums& sums) {
    const std::size_t n = p_.size();
    const double dt = now_ - frame_t_;
    frame_strain_ += std::fabs(frame_u_) * dt;
    const double nn = static_cast<double>(n);
    double v0 = static_cast<double>(sums.vy) / nn;
    double u = 2.0 * static_cast<double>(sums.vy_cos - static_cast<long double>(v0) * sums.cos) / nn;
    // Keep every centre's drift between two refits, (|V0| + |U|) kick_dt, under a tenth of the box:
    // the minimum images of the centres' separations assume it.
    const double limit = 0.1 * cfg_.Ly / cfg_.kick_dt, speed = std::fabs(v0) + std::fabs(u);
    if (speed > limit) {
        v0 *= limit / speed;
        u *= limit / speed;
    }
    for (std::uint32_t i = 0; i < n; ++i) {
        Vec3& c = centre_[i];
        double y = c.y + static_cast<double>(frame_v_[i]) * dt;
        y -= cfg_.Ly * std::floor(y / cfg_.Ly);
        if (y >= cfg_.Ly) y = 0.0;
        c.y = y;
        frame_v_[i] = static_cast<float>(v0 + u * frame_cos_[i]);
        const std::uint32_t cell = cell_index(c.x, y, c.z);
        if (cell != cell_of_[i]) {
            cell_erase(i);
            cell_insert(i, cell);
        }
    }
    frame_v0_ = v0;
    frame_u_ = u;
    frame_t_ = now_;
    set_column_speeds();
}

// The frame's velocity range over each column of cells (x from ix csx to (ix + 1) csx), widened
// for the float each centre keeps its velocity in.
void Engine::set_column_speeds() {
    col_umin_.resize(static_cast<std::size_t>(ncx_));
    col_umax_.resize(static_cast<std::size_t>(ncx_));
    const double eps = 1e-6 * (std::fabs(frame_v0_) + std::fabs(frame_u_)) + 1e-12;
    for (int ix = 0; ix < ncx_; ++ix) {
        double cmin = 0, cmax = 0;
        geom::cos_range(kwave_ * (ix * csx_ - 1e-9), kwave_ * ((ix + 1) * csx_ + 1e-9), cmin, cmax);
        const double a = frame_v0_ + frame_u_ * cmin, b = frame_v0_ + frame_u_ * cmax;
        col_umin_[static_cast<std::size_t>(ix)] = std::min(a, b) - eps;
        col_umax_[static_cast<std::size_t>(ix)] = std::max(a, b) + eps;
    }
}

// A new list centre in the flow frame (x and z set, y set by the caller): its velocity, its
// region and the strain at which its list expires.
//   The bound: particles i and j lie within rho_i and rho_j of their centres, and centres the
// list radius rnl apart along x drift apart along y at most k rnl s |U| per unit time, s the
// largest |sin(k x)| between them (the frame's cosine has slope U k sin). Since their pair was
// last looked at (the later of their two rebuilds) the drift is at most D_i = k rnl s_i times
// the strain since i's rebuild, and the same for j. Each list expires when D_i reaches
// m_i = nl_skin - 2 rho_i; then rho_i + rho_j + drift <= rho_i + rho_j + (m_i + m_j) / 2 =
// nl_skin, and a pair whose centres were the list radius apart cannot have come within the
// interaction range: unlisted pairs never interact.
//   The region's size trades one kind of rebuild for the other: a larger region is left later,
// but leaves less margin, so the list expires sooner. How long a particle stays in a region
// depends on the bed (caged in a settled one, carried in a flowing one), so each list learns
// from its previous one: a region the particle left grows by kFrameGrow, one whose list
// expired shrinks by kFrameShrink. Where the frame does not shear, lists never expire and the
// regions grow to the fixed frame's nl_skin / 2.
void Engine::frame_take_centre(std::uint32_t i, bool expired) {
    const double x = centre_[i].x, skin = cfg_.nl_skin, rnl = r_int_ + skin;
    const double ck = std::cos(kwave_ * x);
    frame_cos_[i] = ck;
    frame_v_[i] = static_cast<float>(frame_v0_ + frame_u_ * ck);
    const double s = geom::max_abs_sin(kwave_ * (x - rnl), kwave_ * (x + rnl));
    const double rate = kwave_ * rnl * s;  // drift per unit strain
    double rho = frame_rho_[i];
    if (rho == 0.0) rho = 0.35 * skin;  // a first list
    else rho *= expired ? kFrameShrink : kFrameGrow;
    rho = std::clamp(rho, 0.1 * skin, 0.5 * skin * (1.0 - 1e-6));
    float rho_f = static_cast<float>(rho);
    if (static_cast<double>(rho_f) > rho) rho_f = std::nextafter(rho_f, 0.0f);  // never above the bound
    frame_rho_[i] = rho_f;
    const double margin = skin - 2.0 * static_cast<double>(rho_f);
    strain_due_[i] = rate > 0.0 ? strain_now() + margin / rate : geom::kNever;
}

// Rebuild of one particle's neighbour list around its current position; the lists stay
// symmetric (j in list(i) iff i in list(j)) and keep their bridge flags.
void Engine::rebuild_list(std::uint32_t i, bool expired) {
    ++ctr_.rebuilds;
    const std::uint64_t old_mark = 4 * ++epoch_;  // mark: old_mark + bridged, +2 once kept
    std::uint32_t* l = &nl_[static_cast<std::size_t>(i) * nl_cap_];
    scratch_old_.assign(l, l + nl_len_[i]);
    for (std::uint32_t e : scratch_old_) mark_[e & kIdMask] = old_mark + ((e & kBridgedBit) ? 1 : 0);

    const Particle& a = p_[i];
    centre_[i] = {a.x, a.y, a.z};
    if (frame_on_) {  // kept, and put in its cell, as where the centre was at frame_t_
        frame_take_centre(i, expired);
        double y = a.y - static_cast<double>(frame_v_[i]) * (now_ - frame_t_);
        y -= cfg_.Ly * std::floor(y / cfg_.Ly);
        if (y >= cfg_.Ly) y = 0.0;
        centre_[i].y = y;
    }
    const std::uint32_t c = cell_index(a.x, centre_[i].y, a.z);
    if (c != cell_of_[i]) {
        cell_erase(i);
        cell_insert(i, c);
    }
    scratch_new_.clear();
    auto take = [&](std::uint32_t k) {
        std::uint64_t& m = mark_[k];
        if ((m & ~std::uint64_t{3}) == old_mark) {  // already a neighbour: keep, with its flag
            const bool br = (m & 1) != 0;
            m |= 2;
            scratch_new_.push_back(br ? (k | kBridgedBit) : k);
        } else {
            list_append(k, i);
            scratch_new_.push_back(k);
        }
    };
    if (frame_on_) for_moving_centres_near(i, take);
    else for_centres_near(i, take);
    for (std::uint32_t e : scratch_old_) {
        const std::uint32_t j = e & kIdMask;
        if ((mark_[j] & 2) == 0) {
            // A bridged pair is always within 1 + s_cb, so its centres are within the list
            // radius: dropping it would be a bug in the region bound.
            if (e & kBridgedBit) fail("bridged pair dropped from neighbour lists");
            list_remove(j, i);
        }
    }
    while (scratch_new_.size() > nl_cap_) grow_lists();
    const auto bonds_end = std::partition(scratch_new_.begin(), scratch_new_.end(),
                                          [](std::uint32_t e) { return (e & kBridgedBit) != 0; });
    nl_bonds_[i] = static_cast<std::uint32_t>(bonds_end - scratch_new_.begin());
    std::copy(scratch_new_.begin(), scratch_new_.end(), nl_.begin() + static_cast<std::ptrdiff_t>(i) * nl_cap_);
    nl_len_[i] = static_cast<std::uint32_t>(scratch_new_.size());
}

// ---------------------------------------------------------------------------------------------
// Running

Engine::Stop Engine::run(double t_stop, const std::function<bool(const Engine&)>& on_sample) {
    for (;;) {
        const double t_next = queue_.empty() ? geom::kNever : queue_.top().t;
        if (cfg_.sample_dt > 0 && next_sample_ <= t_next && next_sample_ <= next_kick_t_ && next_sample_ <= t_stop) {
            now_ = next_sample_;
            take_sample();
            if (on_sample && on_sample(*this)) return Stop::Requested;
            continue;
        }
        if (next_kick_t_ <= t_next && next_kick_t_ <= t_stop) {  // before events of the same instant
            kick_all();
            continue;
        }
        if (t_next > t_stop) {
            if (t_stop > now_) now_ = t_stop;
            return Stop::TimeReached;
        }
        process_next();
    }
}

std::uint64_t Engine::step(std::uint64_t n) {
    std::uint64_t k = 0;
    while (k < n && !queue_.empty() && queue_.top().t < geom::kNever) {
        // samples and kick instants as run() takes them; kicks are not counted as events
        if (cfg_.sample_dt > 0 && next_sample_ <= queue_.top().t && next_sample_ <= next_kick_t_) {
            now_ = next_sample_;
            take_sample();
            continue;
        }
        if (next_kick_t_ <= queue_.top().t) {
            kick_all();
            continue;
        }
        process_next();
        ++k;
    }
    return k;
}

// ---------------------------------------------------------------------------------------------
// Observables

Sample Engine::measure() const {
    // Velocities of the moment: the kicked v_y less the impulse not yet due (vy_offset); the
    // work is the booked one plus that difference of energy, so the ledger closes either way.
    long double ex = 0, ey = 0, ez = 0, pot = 0, ey_kicked = 0, py = 0;
    for (std::uint32_t i = 0; i < p_.size(); ++i) {
        const Particle& q = p_[i];
        const double dt = now_ - q.t;
        const double vz = q.vz - cfg_.g * dt;
        const double z = q.z + (q.vz - 0.5 * cfg_.g * dt) * dt;
        const double vy = q.vy - vy_offset(i);
        ex += 0.5 * q.vx * q.vx;
        ey += 0.5 * vy * vy;
        ey_kicked += 0.5 * q.vy * q.vy;
        ez += 0.5 * vz * vz;
        pot += cfg_.g * z;
        py += vy;
    }
    // Second pass, about the centre-of-mass velocity: E_y* from the deviations themselves (no
    // cancellation of E_y - P_y^2/2N when the bed slides fast), and c1 of v_y - P_y/N.
    const double n = static_cast<double>(p_.size());
    const double vcm = n > 0 ? static_cast<double>(py) / n : 0.0;
    long double ey_star = 0, c1 = 0;
    for (std::uint32_t i = 0; i < p_.size(); ++i) {
        const Particle& q = p_[i];
        const double dv = (q.vy - vy_offset(i)) - vcm;
        ey_star += 0.5 * dv * dv;
        c1 += dv * std::cos(kwave_ * (q.x + q.vx * (now_ - q.t)));
    }
    Sample s{};
    s.t = now_;
    s.E_x = static_cast<double>(ex);
    s.E_y = static_cast<double>(ey);
    s.E_z = static_cast<double>(ez);
    s.kinetic = static_cast<double>(ex + ey + ez);
    s.potential = static_cast<double>(pot);
    s.work = static_cast<double>(work_ + (ey - ey_kicked));
    s.dissipated = static_cast<double>(ctr_.ruptures) * cfg_.E_cb;
    s.bridges = bridges_;
    s.ruptures = ctr_.ruptures;
    s.collisions = ctr_.collisions;
    s.P_y = static_cast<double>(py);
    s.E_y_star = static_cast<double>(ey_star);
    s.c1 = n > 0 ? static_cast<double>(2.0L * c1 / n) : 0.0;
    s.ceiling_hits = ctr_.ceiling_hits - ceiling_hits_sampled_;
    return s;
}

void Engine::take_sample() {
    Sample s = measure();
    const double span = now_ - last_sample_t_;
    s.floor_force = span > 0 ? floor_impulse_ / span : 0.0;
    s.ceiling_force = span > 0 ? ceiling_impulse_ / span : 0.0;
    floor_impulse_ = ceiling_impulse_ = 0;
    ceiling_hits_sampled_ = ctr_.ceiling_hits;
    last_sample_t_ = now_;
    series_.push_back(s);
    record_profiles();
    next_sample_ = static_cast<double>(series_.size()) * cfg_.sample_dt;
}

void Engine::record_profiles() {
    const std::size_t base = profile_log_.size();
    profile_log_.resize(base + 2 * nbx_ + nbz_, 0.0);
    double* vy = &profile_log_[base];
    double* cnt = vy + nbx_;
    double* phi = cnt + nbx_;
    const double bin_vol = cfg_.Lx * cfg_.Ly * cfg_.profile_dz;
    for (std::uint32_t i = 0; i < p_.size(); ++i) {
        const Vec3 r = position(i);
        const int bx = std::clamp(static_cast<int>(r.x / cfg_.Lx * nbx_), 0, nbx_ - 1);
        vy[bx] += p_[i].vy - vy_offset(i);
        cnt[bx] += 1;
        // exact volume of the sphere's slices: pi (u / 4 - u^3 / 3) between slab bounds
        const int lo = std::max(0, static_cast<int>(std::floor((r.z - 0.5) / cfg_.profile_dz)));
        const int hi = std::min(nbz_ - 1, static_cast<int>(std::floor((r.z + 0.5) / cfg_.profile_dz)));
        auto cap = [](double u) { return kPi * (0.25 * u - u * u * u / 3.0); };
        for (int b = lo; b <= hi; ++b) {
            const double u0 = std::clamp(b * cfg_.profile_dz - r.z, -0.5, 0.5);
            const double u1 = std::clamp((b + 1) * cfg_.profile_dz - r.z, -0.5, 0.5);
            phi[b] += (cap(u1) - cap(u0)) / bin_vol;
        }
    }
}

Engine::Profiles Engine::profiles(double t_from) const {
    Profiles out;
    out.x.resize(nbx_);
    out.vy.assign(nbx_, 0.0);
    out.z.resize(nbz_);
    out.phi.assign(nbz_, 0.0);
    for (int b = 0; b < nbx_; ++b) out.x[b] = (b + 0.5) * cfg_.Lx / nbx_;
    for (int b = 0; b < nbz_; ++b) out.z[b] = (b + 0.5) * cfg_.profile_dz;
    std::vector<double> vsum(nbx_, 0.0), csum(nbx_, 0.0);
    const std::size_t stride = 2 * nbx_ + nbz_;
    for (std::size_t s = 0; s < series_.size(); ++s) {
        if (series_[s].t < t_from) continue;
        const double* blk = &profile_log_[s * stride];
        for (int b = 0; b < nbx_; ++b) {
            vsum[b] += blk[b];
            csum[b] += blk[nbx_ + b];
        }
        for (int b = 0; b < nbz_; ++b) out.phi[b] += blk[2 * nbx_ + b];
        ++out.samples;
    }
    if (out.samples == 0) return out;
    for (int b = 0; b < nbz_; ++b) out.phi[b] /= out.samples;
    double vmax = -geom::kNever, vmin = geom::kNever, c1 = 0;
    for (int b = 0; b < nbx_; ++b) {
        out.vy[b] = csum[b] > 0 ? vsum[b] / csum[b] : 0.0;
        vmax = std::max(vmax, out.vy[b]);
        vmin = std::min(vmin, out.vy[b]);
        c1 += out.vy[b] * std::cos(kwave_ * out.x[b]) / nbx_;
    }
    out.dvy = 0.5 * (vmax - vmin);
    out.c1 = c1;
    out.C_f = out.dvy > 0 ? c1 / out.dvy : 0.0;
    return out;
}

Ledger Engine::ledger() const {
    const Sample s = measure();
    Ledger l{};
    l.kinetic = s.kinetic;
    l.potential = s.potential;
    l.dissipated = s.dissipated;
    l.work = s.work;
    l.initial = energy0_;
    l.drift = static_cast<double>(static_cast<long double>(s.kinetic) + s.potential + s.dissipated - s.work - energy0_);
    return l;
}

double Engine::mean_list_length() const {
    double sum = 0;
    for (std::uint32_t len : nl_len_) sum += len;
    return p_.empty() ? 0.0 : sum / static_cast<double>(p_.size());
}

Vec3 Engine::momentum() const {
    long double px = 0, py = 0, pz = 0;
    for (std::uint32_t i = 0; i < p_.size(); ++i) {
        const Vec3 v = velocity(i);
        px += v.x;
        py += v.y;
        pz += v.z;
    }
    return {static_cast<double>(px), static_cast<double>(py), static_cast<double>(pz)};
}

void Engine::check_invariants() const {
    constexpr double tol = 1e-9;
    const std::size_t n = p_.size();
    std::int64_t flagged = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
        const Vec3 r = position(i);
        if (cfg_.walls && (r.z < zf_ - tol || r.z > zc_ + tol))
            fail("particle " + std::to_string(i) + " through a wall at z = " + std::to_string(r.z));
        for (std::uint32_t k = 0; k < nl_len_[i]; ++k) {
            const std::uint32_t e = nl_[static_cast<std::size_t>(i) * nl_cap_ + k];
            const std::uint32_t j = e & kIdMask;
            if (bridged(j, i) != ((e & kBridgedBit) != 0)) fail("asymmetric bridge flag");
            if (((e & kBridgedBit) != 0) != (k < nl_bonds_[i])) fail("bonds not at the front of a list");
            if (e & kBridgedBit) ++flagged;
        }
    }
    if (flagged != 2 * bridges_) fail("bridge count differs from the flagged pairs");
    // Each particle inside its list region around its centre (moving, in the flow frame): the
    // bound that lets an unlisted pair never interact.
    for (std::uint32_t i = 0; i < n; ++i) {
        const Vec3 r = position(i);
        const Vec3 c{centre_[i].x, frame_on_ ? centre_y(i) : centre_[i].y, centre_[i].z};
        const Vec3 d = separation(c, r);
        double r2 = region_r2_, r2xy = region_r2_xy_, hz = region_h_;
        if (frame_on_) {
            const double rho = frame_rho_[i], rxy = rho * frame_cos_theta_;
            r2 = rho * rho;
            r2xy = rxy * rxy;
            hz = rho * frame_sin_theta_;
            if (!(rho > 0.0 && 2.0 * rho < cfg_.nl_skin)) fail("list region outside (0, nl_skin / 2)");
        }
        const bool out = cfg_.g == 0.0 ? d.x * d.x + d.y * d.y + d.z * d.z > r2 + tol
                                       : d.x * d.x + d.y * d.y > r2xy + tol || std::fabs(d.z) > hz + tol;
        if (out) fail("particle " + std::to_string(i) + " outside its list region");
    }
    if (frame_on_)
        for (std::uint32_t i = 0; i < n; ++i)
            if (frame_u_ != 0.0 && strain_due_[i] < strain_now() - tol) fail("a list past its expiry");
    if (bridges_ != static_cast<std::int64_t>(ctr_.bridges_formed - ctr_.ruptures)) fail("bridges != formed - ruptured");
    // Every pair, by brute force over the cell grid of current positions (list completeness
    // is checked too: a pair closer than the interaction range must be in both lists).
    std::vector<Vec3> pos(n);
    for (std::uint32_t i = 0; i < n; ++i) pos[i] = position(i);
    const double reach = r_int_ + tol;
    for (std::uint32_t i = 0; i < n; ++i)
        for (std::uint32_t j = i + 1; j < n; ++j) {
            const Vec3 d = separation(pos[i], pos[j]);
            const double rr = d.x * d.x + d.y * d.y + d.z * d.z;
            if (rr > reach * reach) continue;
            const double r = std::sqrt(rr);
            if (r < 1.0 - tol) fail("overlap of " + std::to_string(i) + " and " + std::to_string(j) + ": r = " + std::to_string(r));
            const bool listed = std::find_if(&nl_[i * static_cast<std::size_t>(nl_cap_)],
                                             &nl_[i * static_cast<std::size_t>(nl_cap_)] + nl_len_[i],
                                             [&](std::uint32_t e) { return (e & kIdMask) == j; }) !=
                                &nl_[i * static_cast<std::size_t>(nl_cap_)] + nl_len_[i];
            if (!listed) fail("interacting pair missing from the neighbour lists");
        }
    for (std::uint32_t i = 0; i < n; ++i)
        for (std::uint32_t k = 0; k < nl_len_[i]; ++k) {
            const std::uint32_t e = nl_[static_cast<std::size_t>(i) * nl_cap_ + k];
            if (!(e & kBridgedBit)) continue;
            const std::uint32_t j = e & kIdMask;
            const Vec3 d = separation(pos[i], pos[j]);
            const double r = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
            if (r > 1.0 + cfg_.s_cb + tol) fail("bridged pair outside its well: r = " + std::to_string(r));
        }
    const Ledger l = ledger();
    const double scale = std::max(1.0, std::fabs(l.initial) + std::fabs(l.work) + l.dissipated);
    if (std::fabs(l.drift) > 1e-9 * scale) fail("energy ledger drift " + std::to_string(l.drift));
}

}  // namespace wetsweep
