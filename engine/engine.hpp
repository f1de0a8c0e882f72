// The event-driven engine. Particle state lives in flat arrays; each particle carries exactly
// one predicted event (the earliest of its pair, wall, forcing and neighbour-list events) in
// an indexed heap, and events of other particles that involved it are invalidated lazily
// through per-particle change counters. All event prediction and invalidation is in
// engine.cpp (predict / process); geometry.hpp holds the root finding, pair_rules.hpp what a
// contact or a bridge edge does.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "engine/event_queue.hpp"

namespace wetsweep {

namespace predict {  // predict_pairs.hpp
struct Frame;
struct Choice;
}  // namespace predict

struct Vec3 {
    double x = 0, y = 0, z = 0;
};

// What the engine simulates; built from a Scene (engine/init.hpp) or directly by tests and
// the benchmark. Units: m = d = 1, g in units of the model's g.
struct EngineConfig {
    double Lx = 10, Ly = 20, H = 7.5;  // periodic in x and y
    bool walls = true;       // flat elastic walls at z = 1/2 and H - 1/2; false: periodic in z
    double g = 1.0;          // gravity along -z (0 for the melt and the hard-sphere bench)
    bool bridges = true;     // capillary bridges; false: plain hard spheres
    double E_cb = 0.375, s_cb = 1.0 / 16.0;
    double F = 0.0;          // shear forcing amplitude
    bool uniform_field = false;  // force F along y whatever x (tests, plain body force)
    // List regions and centres move along y with the bed's flow, u(x) = V0 + U cos(2 pi x / Lx)
    // fitted at each kick instant (engine/README.md, "A list frame that moves with the flow").
    // Bookkeeping only: the same physics, other rounding, far fewer list rebuilds in a flowing
    // bed. (Declared here, beside the other flags, so that the struct keeps its size and layout.)
    bool flow_frame = false;
    double kick_dt = 0.1;    // interval of the forcing's kick instants (all particles at once)
    double nl_skin = 0.4;    // neighbour-list radius minus interaction range
    double sample_dt = 0.5;  // observables sampled every sample_dt (0: never)
    int profile_bins_x = 0;  // v_y(x) bins (0: round(Lx))
    double profile_dz = 0.25;   // phi(z) bin height
    std::uint64_t check_every = 0;  // debug mode: check every invariant after this many events
};

// None: nothing before the next kick instant (which predicts every particle anew).
enum class EventKind : std::uint8_t { None, Contact, Edge, Floor, Ceiling, Rebuild };

struct Counters {
    std::uint64_t collisions = 0;        // hard-core contacts
    std::uint64_t edge_reflections = 0;  // bridged pair turned back at r = 1 + s_cb
    std::uint64_t ruptures = 0;
    std::uint64_t bridges_formed = 0;
    std::uint64_t floor_hits = 0, ceiling_hits = 0;
    std::uint64_t kicks = 0;             // forcing impulses (bookkeeping, not physical events)
    std::uint64_t kick_instants = 0;     // instants at which every particle took its impulse
    std::uint64_t rebuilds = 0;          // neighbour-list rebuilds (bookkeeping)
    std::uint64_t stale = 0;             // invalidated predictions popped (bookkeeping)
    std::uint64_t list_growths = 0;      // neighbour-list capacity doublings
    // Physical events only: what events_per_s counts.
    std::uint64_t physical() const {
        return collisions + edge_reflections + ruptures + floor_hits + ceiling_hits;
    }
};

struct Sample {
    double t;
    double E_x, E_y, E_z;   // sum of v_a^2 / 2 over particles
    double kinetic, potential;
    double work, dissipated;
    std::int64_t bridges;
    std::uint64_t ruptures, collisions;
    double floor_force, ceiling_force;  // mean wall force since the previous sample
    // Along the force, in the bed's centre-of-mass frame (a rigid slide of the whole bed, which
    // a finite-N density fluctuation drives on the frictionless floor, contributes to neither):
    double P_y;       // total momentum sum v_y
    double E_y_star;  // E_y - P_y^2 / (2N): kinetic energy along y relative to the centre of mass
    double c1;        // (2/N) sum (v_y - P_y/N) cos(2 pi x / Lx): cosine amplitude of v_y(x)
    std::uint64_t ceiling_hits;  // top-wall hits since the previous sample
};

struct Ledger {
    double kinetic, potential, dissipated, work;
    double initial;  // kinetic + potential at t = 0
    double drift;    // kinetic + potential + dissipated - work - initial
};

class Engine {
public:
    Engine(const EngineConfig& cfg, const std::vector<Vec3>& pos, const std::vector<Vec3>& vel);

    enum class Stop { TimeReached, Requested };
    // Advances to t_stop. on_sample, when given, is called after each sample and may ask to stop.
    Stop run(double t_stop, const std::function<bool(const Engine&)>& on_sample = {});
    // Processes up to n more events of any kind (for tests and the benchmark); returns how
    // many it processed (fewer only when no event is left).
    std::uint64_t step(std::uint64_t n);

    double time() const { return now_; }
    std::size_t size() const { return p_.size(); }
    const EngineConfig& config() const { return cfg_; }
    const Counters& counters() const { return ctr_; }
    // The lane set of the neighbour loops (predict_pairs.hpp): "avx2", "sse2" or "portable".
    const char* simd() const { return simd_; }
    const std::vector<Sample>& series() const { return series_; }

    // State at the current time (each particle's local clock brought forward, read-only).
    Vec3 position(std::uint32_t i) const;
    Vec3 velocity(std::uint32_t i) const;
    bool bridged(std::uint32_t i, std::uint32_t j) const;
    std::int64_t bridges() const { return bridges_; }
    double mean_list_length() const;  // neighbour-list entries per particle (tuning figure)
    Ledger ledger() const;
    Vec3 momentum() const;
    Sample measure() const;  // observables now, without recording

    // Time-averaged profiles over the samples with t >= t_from.
    struct Profiles {
        std::vector<double> x, vy;       // bin centres along x and mean v_y in each
        double dvy = 0, c1 = 0, C_f = 0;  // amplitude (max - min) / 2, first cosine coefficient, c1 / dvy
        std::vector<double> z, phi;      // bin centres along z and packing fraction
        int samples = 0;
    };
    Profiles profiles(double t_from) const;

    // Throws std::logic_error naming the first broken invariant (overlap, bridge outside its
    // well, particle through a wall, bridge bookkeeping, energy ledger).
    void check_invariants() const;

    // Full state, versioned and checksummed; a loaded engine continues bit-identically.
    void save(std::ostream& out, const std::string& meta) const;
    static Engine load(std::istream& in, std::string* meta);

private:
    Engine() = default;
    struct alignas(64) Particle {
        double x, y, z, t;     // position at the particle's local time t
        double vx, vy, vz;     // velocity at t
        std::uint32_t count;   // bumped at every velocity change: invalidates partners' events
        std::uint32_t pad;
    };
    struct Event {
        EventKind kind;
        std::uint32_t partner;
        std::uint32_t partner_count;
    };

    void setup_derived();
    void advance(std::uint32_t i);
    double predict_time(std::uint32_t i);  // sets ev_[i], returns the event's absolute time
    void predict(std::uint32_t i) { queue_.update(i, predict_time(i)); }
    void process_next();
    void kick_all();  // the impulses of one kick instant, then every prediction anew
    double vy_offset(std::uint32_t i) const;  // internal v_y minus the observed one
    // The flow frame (cfg_.flow_frame): a list centre's y now, and the frame's strain so far
    double centre_y(std::uint32_t i) const { return centre_[i].y + double(frame_v_[i]) * (now_ - frame_t_); }
    double strain_now() const { return frame_strain_ + std::fabs(frame_u_) * (now_ - frame_t_); }
    struct FrameSums {  // over the kicked velocities of a kick instant
        long double vy = 0, vy_cos = 0, cos = 0;
    };
    void frame_refit(const FrameSums& s);  // at a kick instant
    void frame_take_centre(std::uint32_t i, bool expired);  // at a rebuild: the new centre's velocity, region, expiry
    void pair_event(std::uint32_t i, const Event& e);
    void wall_event(std::uint32_t i, bool floor);
    void rebuild_list(std::uint32_t i, bool expired);  // expired: the flow frame's list expiry, not an exit
    void build_cells_and_lists();
    void take_sample();
    void set_bridge(std::uint32_t i, std::uint32_t j, bool on);
    void list_append(std::uint32_t owner, std::uint32_t entry);
    void list_remove(std::uint32_t owner, std::uint32_t j);
    void grow_lists();
    std::uint32_t cell_index(double x, double y, double z) const;
    Vec3 separation(const Vec3& from, const Vec3& to) const;  // minimum image of to - from
    struct CellWindow;  // the cells around a centre (engine.cpp)
    CellWindow cell_window(const Vec3& c, std::uint32_t cell) const;
    template <class F>
    void for_centres_near(std::uint32_t i, F&& f) const;
    template <class F>
    void for_moving_centres_near(std::uint32_t i, F&& f) const;  // the flow frame's
    void set_column_speeds();
    void cell_insert(std::uint32_t i, std::uint32_t c);
    void cell_erase(std::uint32_t i);
    void record_profiles();

    EngineConfig cfg_;
    // derived constants
    double hLx_ = 0, hLy_ = 0, hLz_ = 0, zf_ = 0, zc_ = 0;
    double r_int_ = 1, edge2_ = 1, rnl2_ = 1, region_r_ = 0, region_r2_xy_ = 0, region_h_ = 0, region_r2_ = 0, kwave_ = 0;
    int ncx_ = 1, ncy_ = 1, ncz_ = 1;
    double csx_ = 1, csy_ = 1, csz_ = 1;
    int nbx_ = 1, nbz_ = 1;

    double now_ = 0;
    std::vector<Particle> p_;
    std::vector<Event> ev_;
    // Kick-drift-kick forcing: at t_k = k kick_dt every particle takes the impulse f_i w
    // (w = kick_dt / 2 at t_0, kick_dt after: two merged half kicks), f_i = its force then.
    std::vector<double> kick_force_;  // f_i of each particle's last impulse
    double covered_until_ = 0;        // the impulses so far stand for the force up to here
    std::uint64_t kick_index_ = 0;    // k of the next kick instant
    double next_kick_t_ = 0;          // t_k of the next kick instant (kNever without forcing)
    std::vector<double> keys_;        // scratch: every particle's event time at a kick
    std::vector<Vec3> centre_;        // position at the last list rebuild (flow frame: y at frame_t_)
    // The flow frame (empty without it). Between two kick instants the frame is fixed: centre i
    // moves along y at frame_v_[i] = V0 + U cos(k x_i) (kept as a float: only its consistent use
    // matters, and the array is read for every candidate of a rebuild). Two centres drift apart
    // by at most k |dx| max|sin| times the frame's strain S = integral of |U| dt, so each list
    // expires when S reaches strain_due_[i]; the list radius keeps a margin for that drift.
    bool frame_on_ = false;
    double frame_t_ = 0;       // when the frame was last refitted (centre_ y's are at this time)
    double frame_v0_ = 0, frame_u_ = 0;
    double frame_strain_ = 0;  // S at frame_t_
    std::vector<float> frame_v_;
    std::vector<double> frame_cos_;   // cos(k x) at each centre
    std::vector<double> strain_due_;  // S at which each particle's list expires
    // Each list's region radius rho_i (a vertical cylinder at the frame's angle): the list holds
    // the rest of nl_skin / 2 for the drift, so two lists' regions and drift never sum past nl_skin.
    std::vector<float> frame_rho_;
    std::vector<double> col_umin_, col_umax_;  // the frame's velocity range in each column of cells (derived)
    double frame_cos_theta_ = 1, frame_sin_theta_ = 0;  // the regions' angle (kFrameRegionTheta)
    EventQueue queue_;
    void (*pair_loops_)(const predict::Frame&, predict::Choice&) = nullptr;  // chosen in setup_derived
    const char* simd_ = "";

    // cells over list centres (doubly linked per cell)
    std::vector<std::int32_t> cell_head_, cell_next_, cell_prev_;
    std::vector<std::uint32_t> cell_of_;
    // neighbour lists: particle i owns nl_[i * nl_cap_ .. + nl_len_[i]); bit 31 = bridged
    std::uint32_t nl_cap_ = 0;
    std::vector<std::uint32_t> nl_, nl_len_, nl_bonds_;  // bonds first: nl_bonds_[i] of them
    std::vector<std::uint64_t> mark_;
    std::uint64_t epoch_ = 0;
    std::vector<std::uint32_t> scratch_old_, scratch_new_;

    Counters ctr_;
    std::int64_t bridges_ = 0;
    long double work_ = 0;
    double energy0_ = 0;
    double floor_impulse_ = 0, ceiling_impulse_ = 0;
    double next_sample_ = 0;
    double last_sample_t_ = 0;
    std::uint64_t since_check_ = 0;
    std::uint64_t ceiling_hits_sampled_ = 0;  // ctr_.ceiling_hits at the last sample
    std::uint64_t same_instant_ = 0;  // events in a row at one time: the zero-time loop guard
    std::vector<Sample> series_;
    std::vector<double> profile_log_;  // per sample: vy sums [nbx], counts [nbx], phi [nbz]
};

}  // namespace wetsweep
