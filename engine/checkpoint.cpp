// Checkpoints: the engine's whole state, byte for byte, so that a restored run makes exactly
// the same floating-point operations as the uninterrupted one. Layout: magic, format version,
// payload size, payload, FNV-1a 64 checksum of the payload. A file of another version, a
// truncated or altered one, is refused with a message saying which.
#include <cstring>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "engine/engine.hpp"
#include "engine/hash.hpp"

namespace wetsweep {

namespace {
constexpr char kMagic[8] = {'W', 'E', 'T', 'S', 'W', 'C', 'K', '\0'};
constexpr std::uint32_t kFormatVersion = 3;  // 2: kick-drift-kick forcing; 3: Sample gained P_y, E_y_star, c1, ceiling_hits
// Format 3 followed by the flow frame's state; written only by runs in the flow frame, so that
// every other run's checkpoint stays byte for byte what it was.
constexpr std::uint32_t kFormatFlowFrame = 4;

struct Writer {
    std::string buf;
    template <class T>
    void pod(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        buf.append(reinterpret_cast<const char*>(&v), sizeof(T));
    }
    template <class T>
    void vec(const std::vector<T>& v) {
        pod<std::uint64_t>(v.size());
        buf.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    }
    void str(const std::string& s) {
        pod<std::uint64_t>(s.size());
        buf.append(s);
    }
};

struct Reader {
    const std::string& buf;
    std::size_t at = 0;
    void need(std::size_t n) {
        if (buf.size() - at < n) throw std::runtime_error("checkpoint truncated inside its payload");
    }
    template <class T>
    void pod(T& v) {
        need(sizeof(T));
        std::memcpy(&v, buf.data() + at, sizeof(T));
        at += sizeof(T);
    }
    template <class T>
    void vec(std::vector<T>& v) {
        std::uint64_t n = 0;
        pod(n);
        if (n > (buf.size() - at) / sizeof(T)) throw std::runtime_error("checkpoint array longer than the file");
        v.resize(n);
        std::memcpy(v.data(), buf.data() + at, n * sizeof(T));
        at += n * sizeof(T);
    }
    void str(std::string& s) {
        std::uint64_t n = 0;
        pod(n);
        need(n);
        s.assign(buf, at, n);
        at += n;
    }
};
}  // namespace

void Engine::save(std::ostream& out, const std::string& meta) const {
    Writer w;
    w.str(meta);
    w.pod(cfg_);
    w.pod(now_);
    w.vec(p_);
    w.vec(ev_);
    w.vec(kick_force_);
    w.pod(covered_until_);
    w.pod(kick_index_);
    w.pod(next_kick_t_);
    w.vec(centre_);
    w.vec(queue_.entries());
    w.vec(cell_head_);
    w.vec(cell_next_);
    w.vec(cell_prev_);
    w.vec(cell_of_);
    w.pod(nl_cap_);
    w.vec(nl_);
    w.vec(nl_len_);
    w.vec(nl_bonds_);
    w.pod(ctr_);
    w.pod(bridges_);
    w.pod(work_);
    w.pod(energy0_);
    w.pod(floor_impulse_);
    w.pod(ceiling_impulse_);
    w.pod(next_sample_);
    w.pod(last_sample_t_);
    w.pod(since_check_);
    w.pod(ceiling_hits_sampled_);
    w.vec(series_);
    w.vec(profile_log_);
    if (frame_on_) {
        w.pod(frame_t_);
        w.pod(frame_v0_);
        w.pod(frame_u_);
        w.pod(frame_strain_);
        w.vec(frame_v_);
        w.vec(frame_cos_);
        w.vec(strain_due_);
        w.vec(frame_rho_);
    }
    const std::uint32_t version = frame_on_ ? kFormatFlowFrame : kFormatVersion;
    const std::uint64_t size = w.buf.size(), sum = fnv1a(w.buf);
    out.write(kMagic, sizeof kMagic);
    out.write(reinterpret_cast<const char*>(&version), sizeof version);
    out.write(reinterpret_cast<const char*>(&size), sizeof size);
    out.write(w.buf.data(), static_cast<std::streamsize>(w.buf.size()));
    out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
    if (!out) throw std::runtime_error("could not write the checkpoint");
}

Engine Engine::load(std::istream& in, std::string* meta) {
    char magic[sizeof kMagic];
    std::uint32_t version = 0;
    std::uint64_t size = 0, sum = 0;
    if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0)
        throw std::runtime_error("not a wetsweep checkpoint (bad magic)");
    if (!in.read(reinterpret_cast<char*>(&version), sizeof version) ||
        (version != kFormatVersion && version != kFormatFlowFrame))
        throw std::runtime_error("checkpoint format version " + std::to_string(version) + ", this engine reads " +
                                 std::to_string(kFormatVersion) + " and " + std::to_string(kFormatFlowFrame));
    if (!in.read(reinterpret_cast<char*>(&size), sizeof size)) throw std::runtime_error("checkpoint header truncated");
    // Read what the stream holds before trusting the size field: a damaged field must not
    // make the reader allocate gigabytes.
    std::string buf;
    {
        char chunk[1 << 16];
        while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
            buf.append(chunk, static_cast<std::size_t>(in.gcount()));
            if (buf.size() > size + sizeof sum) break;
        }
    }
    if (buf.size() != size + sizeof sum)
        throw std::runtime_error("checkpoint truncated or with trailing data (size field " + std::to_string(size) +
                                 ", payload " + std::to_string(buf.size()) + " bytes)");
    std::memcpy(&sum, buf.data() + size, sizeof sum);
    buf.resize(size);
    if (fnv1a(buf) != sum) throw std::runtime_error("checkpoint checksum mismatch (file altered or corrupt)");

    Engine e;
    Reader r{buf};
    std::string m;
    r.str(m);
    if (meta) *meta = m;
    r.pod(e.cfg_);
    // format 3 predates the flag (its byte may hold the struct's old padding)
    if (version == kFormatVersion) e.cfg_.flow_frame = false;
    e.setup_derived();
    if (e.frame_on_ != (version == kFormatFlowFrame))
        throw std::runtime_error("checkpoint of format " + std::to_string(version) +
                                 (e.frame_on_ ? " without" : " with") + " the flow frame its settings say");
    r.pod(e.now_);
    r.vec(e.p_);
    r.vec(e.ev_);
    r.vec(e.kick_force_);
    r.pod(e.covered_until_);
    r.pod(e.kick_index_);
    r.pod(e.next_kick_t_);
    r.vec(e.centre_);
    std::vector<EventQueue::Entry> heap;
    r.vec(heap);
    e.queue_.restore(std::move(heap), e.p_.size());
    r.vec(e.cell_head_);
    r.vec(e.cell_next_);
    r.vec(e.cell_prev_);
    r.vec(e.cell_of_);
    r.pod(e.nl_cap_);
    r.vec(e.nl_);
    r.vec(e.nl_len_);
    r.vec(e.nl_bonds_);
    r.pod(e.ctr_);
    r.pod(e.bridges_);
    r.pod(e.work_);
    r.pod(e.energy0_);
    r.pod(e.floor_impulse_);
    r.pod(e.ceiling_impulse_);
    r.pod(e.next_sample_);
    r.pod(e.last_sample_t_);
    r.pod(e.since_check_);
    r.pod(e.ceiling_hits_sampled_);
    r.vec(e.series_);
    r.vec(e.profile_log_);
    if (e.frame_on_) {
        r.pod(e.frame_t_);
        r.pod(e.frame_v0_);
        r.pod(e.frame_u_);
        r.pod(e.frame_strain_);
        r.vec(e.frame_v_);
        r.vec(e.frame_cos_);
        r.vec(e.strain_due_);
        r.vec(e.frame_rho_);
        e.set_column_speeds();
    }
    if (r.at != buf.size()) throw std::runtime_error("checkpoint has trailing data");
    const std::size_t n = e.p_.size();
    if (e.ev_.size() != n || e.kick_force_.size() != n || e.nl_.size() != n * e.nl_cap_ || e.cell_of_.size() != n ||
        (e.frame_on_ && (e.frame_v_.size() != n || e.frame_cos_.size() != n || e.strain_due_.size() != n ||
                         e.frame_rho_.size() != n)))
        throw std::runtime_error("checkpoint arrays disagree in size");
    // Marks only matter relative to the epoch; a fresh start of both behaves the same.
    e.mark_.assign(n, 0);
    e.epoch_ = 0;
    e.scratch_old_.reserve(e.nl_cap_);
    e.scratch_new_.reserve(e.nl_cap_);
    return e;
}

}  // namespace wetsweep
