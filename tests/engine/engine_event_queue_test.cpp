// The engine's event queue (engine/event_queue.hpp) on its own, against a sorted reference
// (a std::set of (key, id) pairs). The queue holds one entry per id for good: the engine
// "pushes" an id by giving it a finite time, "removes" it by giving it +inf (never), and
// "pops" by reading top() and rescheduling that id. Random sequences of these, with keys
// drawn from a few values so that ties are common, are checked after every step: the top
// has the smallest key and is one of the ids holding it, the heap array keeps every id once
// with its key, and a queue restored from its entries (a checkpoint) goes on exactly alike.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "engine/event_queue.hpp"

namespace wetsweep {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The reference: every id's key, and the (key, id) pairs in order.
struct Reference {
    std::vector<double> key;
    std::set<std::pair<double, std::uint32_t>> sorted;
    void build(const std::vector<double>& keys) {
        key = keys;
        sorted.clear();
        for (std::uint32_t i = 0; i < keys.size(); ++i) sorted.insert({keys[i], i});
    }
    void update(std::uint32_t id, double t) {
        sorted.erase({key[id], id});
        key[id] = t;
        sorted.insert({t, id});
    }
    double min_key() const { return sorted.begin()->first; }
};

// Checks the queue against the reference; returns a description of the first difference.
std::string compare(const EventQueue& q, const Reference& ref) {
    if (q.size() != ref.key.size()) return "size " + std::to_string(q.size());
    if (q.empty()) return ref.key.empty() ? "" : "empty";
    const EventQueue::Entry top = q.top();
    if (!(top.t == ref.min_key())) return "top key " + std::to_string(top.t) + ", want " + std::to_string(ref.min_key());
    if (top.id >= ref.key.size() || !(ref.key[top.id] == top.t))
        return "top id " + std::to_string(top.id) + " does not hold the smallest key";
    // The heap array: each id once, with its current key, no child before its parent.
    const auto& e = q.entries();
    std::vector<int> seen(ref.key.size(), 0);
    for (std::size_t k = 0; k < e.size(); ++k) {
        if (e[k].id >= seen.size() || seen[e[k].id]++) return "id " + std::to_string(e[k].id) + " twice or unknown";
        if (!(e[k].t == ref.key[e[k].id])) return "id " + std::to_string(e[k].id) + " holds a stale key";
        if (k > 0 && e[k].t < e[(k - 1) / 4].t) return "heap order broken at " + std::to_string(k);
    }
    return "";
}

// A key drawn so that ties (a few round values) and +inf are frequent.
double draw_key(std::mt19937_64& rng, double now) {
    const int kind = static_cast<int>(rng() % 8);
    if (kind == 0) return kInf;
    if (kind <= 3) return now + 0.25 * static_cast<double>(rng() % 8);  // ties
    return now + std::uniform_real_distribution<double>(0.0, 2.0)(rng);
}

// One random sequence over n ids; `twin` is a queue restored from q's entries mid-way, which
// must then give exactly the same tops (id included) as q.
void random_sequence(std::size_t n, std::uint64_t seed, int steps) {
    SCOPED_TRACE("n = " + std::to_string(n) + ", seed = " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    std::vector<double> keys(n);
    for (double& k : keys) k = draw_key(rng, 0.0);
    EventQueue q;
    Reference ref;
    q.build(keys);
    ref.build(keys);
    ASSERT_EQ(compare(q, ref), "") << "after build";
    EventQueue twin;
    bool twinned = false;
    double now = 0;
    for (int step = 0; step < steps; ++step) {
        const std::uint32_t id = static_cast<std::uint32_t>(rng() % n);
        const int op = static_cast<int>(rng() % 6);
        std::uint32_t target = id;
        double t = 0;
        const char* what = "";
        if (op == 0) {  // pop: the earliest event happens; its id is rescheduled later (or never)
            target = q.top().id;
            if (q.top().t < kInf) now = q.top().t;
            t = draw_key(rng, now);
            what = "pop";
        } else if (op == 1) {  // remove
            t = kInf;
            what = "remove";
        } else if (op == 2) {  // push (an id that had no event gets one)
            t = draw_key(rng, now);
            what = "push";
        } else if (op == 3) {  // earlier (to a tie with the top, or before it)
            t = rng() % 2 ? q.top().t : (ref.key[id] < kInf ? now + 0.5 * (ref.key[id] - now) : now);
            what = "earlier";
        } else if (op == 4) {  // later
            t = ref.key[id] < kInf ? ref.key[id] + 0.25 * static_cast<double>(1 + rng() % 4) : kInf;
            what = "later";
        } else {  // the same key again
            t = ref.key[id];
            what = "same";
        }
        q.update(target, t);
        ref.update(target, t);
        ASSERT_EQ(compare(q, ref), "") << "step " << step << " (" << what << " id " << target << " to " << t << ")";
        if (twinned) {
            twin.update(target, t);
            ASSERT_EQ(twin.top().id, q.top().id) << "restored queue breaks a tie differently at step " << step;
            ASSERT_EQ(twin.top().t, q.top().t);
        } else if (step == steps / 2) {
            twin.restore(q.entries(), n);
            twinned = true;
        }
    }
}

TEST(EventQueue, RandomSequencesMatchASortedReference) {
    // Sizes around the 4-ary tree's shapes: a lone root, partial and full sibling groups.
    for (std::size_t n : {1, 2, 3, 4, 5, 6, 16, 17, 21, 22, 85, 86, 1000})
        for (std::uint64_t seed = 1; seed <= 4; ++seed) random_sequence(n, seed * 7919 + n, 3000);
}

TEST(EventQueue, DrainingByPopsGivesTheKeysInOrder) {
    // Pops until every id is at +inf: the popped keys are the sorted keys, each id popped once,
    // and tied ids all come out at their common time.
    std::mt19937_64 rng(42);
    for (std::size_t n : {1, 4, 5, 33, 500}) {
        std::vector<double> keys(n);
        for (double& k : keys) k = draw_key(rng, 10.0);
        std::vector<double> want = keys;
        std::sort(want.begin(), want.end());
        EventQueue q;
        q.build(keys);
        std::vector<double> got;
        std::vector<int> popped(n, 0);
        while (q.top().t < kInf) {
            got.push_back(q.top().t);
            ++popped[q.top().id];
            q.update(q.top().id, kInf);
        }
        want.erase(std::find(want.begin(), want.end(), kInf), want.end());
        EXPECT_EQ(got, want) << "n = " << n;
        for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(popped[i], keys[i] < kInf ? 1 : 0) << "id " << i;
        EXPECT_EQ(q.size(), n) << "removal keeps the id's entry (at +inf)";
    }
}

TEST(EventQueue, AllTiedAndAllInfinite) {
    for (double key : {3.0, kInf}) {
        EventQueue q;
        Reference ref;
        const std::vector<double> keys(9, key);
        q.build(keys);
        ref.build(keys);
        EXPECT_EQ(compare(q, ref), "");
        // Moving any one id earlier makes it the top; moving it back leaves a tie.
        for (std::uint32_t id = 0; id < 9; ++id) {
            q.update(id, 1.0);
            ref.update(id, 1.0);
            EXPECT_EQ(q.top().id, id);
            EXPECT_EQ(compare(q, ref), "");
            q.update(id, key);
            ref.update(id, key);
            EXPECT_EQ(compare(q, ref), "");
        }
    }
}

TEST(EventQueue, ResetAndRebuild) {
    EventQueue q;
    q.reset(0);
    EXPECT_TRUE(q.empty());
    q.build({2.0, 1.0});
    EXPECT_EQ(q.top().id, 1u);
    q.build({5.0, 7.0, 0.5});  // a second build replaces the first entirely
    EXPECT_EQ(q.size(), 3u);
    EXPECT_EQ(q.top().id, 2u);
    EXPECT_EQ(q.top().t, 0.5);
}

}  // namespace
}  // namespace wetsweep
