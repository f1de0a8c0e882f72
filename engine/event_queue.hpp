// Priority queue of the engine: one entry per particle, keyed by the time of that particle's
// next predicted event (the particle is the event). An indexed 4-ary min-heap: an update moves
// one entry up or down in place, so rescheduling a particle never allocates; the shallow tree
// (8 levels at 1e5 particles) with keys stored beside the ids keeps sift-downs in cache.
#pragma once

#include <cstdint>
#include <vector>

namespace wetsweep {

class EventQueue {
public:
    struct Entry {
        double t;
        std::uint32_t id;
    };

    void reset(std::size_t n) {
        heap_.clear();
        heap_.reserve(n);
        pos_.assign(n, kAbsent);
    }
    // Builds the heap from every id's key at once (O(n)).
    void build(const std::vector<double>& keys) {
        reset(keys.size());
        for (std::uint32_t i = 0; i < keys.size(); ++i) {
            pos_[i] = static_cast<std::uint32_t>(heap_.size());
            heap_.push_back({keys[i], i});
        }
        for (std::size_t k = heap_.size(); k-- > 0;) sift_down(k);
    }
    bool empty() const { return heap_.empty(); }
    const Entry& top() const { return heap_.front(); }
    std::size_t size() const { return heap_.size(); }

    // Sets the key of id, which must be in the heap.
    void update(std::uint32_t id, double t) {
        const std::size_t k = pos_[id];
        const double old = heap_[k].t;
        heap_[k].t = t;
        if (t < old) sift_up(k);
        else sift_down(k);
    }

    // Raw access for checkpoints: the heap array is saved and restored verbatim so that a
    // resumed run breaks ties exactly as the uninterrupted one.
    const std::vector<Entry>& entries() const { return heap_; }
    void restore(std::vector<Entry> entries, std::size_t n) {
        heap_ = std::move(entries);
        pos_.assign(n, kAbsent);
        for (std::size_t k = 0; k < heap_.size(); ++k) pos_[heap_[k].id] = static_cast<std::uint32_t>(k);
    }

private:
    static constexpr std::uint32_t kAbsent = 0xffffffffu;
    void place(std::size_t k, const Entry& e) {
        heap_[k] = e;
        pos_[e.id] = static_cast<std::uint32_t>(k);
    }
    void sift_up(std::size_t k) {
        const Entry e = heap_[k];
        while (k > 0) {
            const std::size_t parent = (k - 1) / 4;
            if (!(e.t < heap_[parent].t)) break;
            place(k, heap_[parent]);
            k = parent;
        }
        place(k, e);
    }
    void sift_down(std::size_t k) {
        const Entry e = heap_[k];
        const std::size_t n = heap_.size();
        for (;;) {
            const std::size_t first = 4 * k + 1;
            if (first >= n) break;
            std::size_t best = first;
            if (first + 4 <= n) {  // all four children: selects without branches (same ties)
                const Entry* ch = &heap_[first];
                std::size_t b01 = ch[1].t < ch[0].t ? 1 : 0;
                std::size_t b23 = ch[3].t < ch[2].t ? 3 : 2;
                best = first + (ch[b23].t < ch[b01].t ? b23 : b01);
            } else {
                for (std::size_t c = first + 1; c < n; ++c)
                    if (heap_[c].t < heap_[best].t) best = c;
            }
            if (!(heap_[best].t < e.t)) break;
            place(k, heap_[best]);
            k = best;
        }
        place(k, e);
    }

    std::vector<Entry> heap_;
    std::vector<std::uint32_t> pos_;
};

}  // namespace wetsweep
