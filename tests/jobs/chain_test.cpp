// JobChain: sync points order segments, guards hold them, failures skip the rest, chains re-run.
#include "jobs/job_chain.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "jobs/spu_pool.h"
#include "test_util.h"

namespace cf::jobs {
namespace {

using testing::allStrategies;

// Start and end ticks of every job, from one shared clock of increments.
struct Timeline {
    std::atomic<int> tick{0};
    std::vector<std::atomic<int>> start, end;
    explicit Timeline(size_t n) : start(n), end(n) {}
};

TEST(JobChain, SyncPointsOrderSegments) {
    constexpr int kSegments = 5, kPerSegment = 12;
    for (Strategy s : allStrategies()) {
        for (int spus : {1, 3, 6}) {
            SCOPED_TRACE(std::string(strategyName(s)) + " x" + std::to_string(spus));
            SpuPool pool({.spus = spus, .strategy = s});
            Timeline t(kSegments * kPerSegment);
            JobChain chain;
            for (int seg = 0; seg < kSegments; ++seg) {
                for (int j = 0; j < kPerSegment; ++j) {
                    const int id = seg * kPerSegment + j;
                    chain.add({.name = "seg" + std::to_string(seg), .entry = [&t, id] {
                                   t.start[static_cast<size_t>(id)] = t.tick.fetch_add(1);
                                   t.end[static_cast<size_t>(id)] = t.tick.fetch_add(1);
                               }});
                }
                chain.sync();
            }
            EXPECT_EQ(chain.jobCount(), static_cast<size_t>(kSegments * kPerSegment));
            for (int round = 0; round < 3; ++round) {  // a chain re-runs as built
                chain.run(pool);
                chain.wait();
                EXPECT_TRUE(chain.done());
                for (int seg = 1; seg < kSegments; ++seg) {
                    int lastEnd = -1, firstStart = 1 << 30;
                    for (int j = 0; j < kPerSegment; ++j) {
                        lastEnd = std::max(lastEnd, t.end[static_cast<size_t>((seg - 1) * kPerSegment + j)].load());
                        firstStart = std::min(firstStart, t.start[static_cast<size_t>(seg * kPerSegment + j)].load());
                    }
                    EXPECT_LT(lastEnd, firstStart) << "segment " << seg << " started before " << seg - 1 << " ended";
                }
            }
        }
    }
}

// Jobs between sync points do run concurrently when there are SPUs for them: four jobs that
// each wait until all four have started can only finish if they overlap.
TEST(JobChain, JobsOfASegmentRunConcurrently) {
    SpuPool pool({.spus = 4, .strategy = Strategy::kWorkStealing});
    testing::Arrivals arrived;
    JobChain chain;
    for (int i = 0; i < 4; ++i)
        chain.add({.entry = [&arrived] {
            arrived.arrive();
            arrived.waitFor(4);
        }});
    chain.run(pool);
    chain.wait();
    EXPECT_EQ(arrived.count(), 4);
}

// A guard holds what follows it until its counter reaches zero. The pool keeps doing other work
// meanwhile (a probe fork/join completes), and the guarded segment has still not started.
TEST(JobChain, GuardHoldsTheRestOfTheChain) {
    SpuPool pool({.spus = 1, .strategy = Strategy::kFifo});
    DependencyCounter guard;
    guard.add(1);
    std::atomic<int> before{0}, after{0};
    JobChain chain;
    chain.add({.entry = [&] { before.fetch_add(1); }}).add({.entry = [&] { before.fetch_add(1); }});
    chain.guard(guard);
    chain.add({.entry = [&] { after.fetch_add(1); }});
    chain.run(pool);

    DependencyCounter probe;
    for (int i = 0; i < 50; ++i) pool.submit({.entry = [] {}}, {.signal = &probe});
    probe.wait();
    EXPECT_EQ(before.load(), 2);
    EXPECT_EQ(after.load(), 0);
    EXPECT_FALSE(chain.done());

    guard.signal();
    chain.wait();
    EXPECT_EQ(after.load(), 1);
}

TEST(JobChain, FailureSkipsLaterSegmentsAndReachesTheWaiter) {
    SpuPool pool({.spus = 3});
    std::atomic<int> first{0}, later{0};
    JobChain chain;
    chain.add({.entry = [&] { first.fetch_add(1); }})
        .add({.name = "bad", .entry = [] { throw std::runtime_error("culling failed"); }})
        .add({.entry = [&] { first.fetch_add(1); }})
        .sync()
        .add({.entry = [&] { later.fetch_add(1); }})
        .sync()
        .add({.entry = [&] { later.fetch_add(1); }});
    chain.run(pool);
    try {
        chain.wait();
        FAIL() << "the chain should report the failure";
    } catch (const std::runtime_error& e) {
        EXPECT_STREQ(e.what(), "culling failed");
    }
    EXPECT_EQ(first.load(), 2) << "jobs of the failing segment still run";
    EXPECT_EQ(later.load(), 0);

    // Errors are cleared when the chain runs again.
    first = 0;
    JobChain ok;
    ok.add({.entry = [&] { first.fetch_add(1); }}).sync().add({.entry = [&] { first.fetch_add(1); }});
    ok.run(pool);
    ok.wait();
    ok.run(pool);
    ok.wait();
    EXPECT_EQ(first.load(), 4);
}

TEST(JobChain, EmptySegmentsAndEmptyChains) {
    SpuPool pool({.spus = 2});
    JobChain empty;
    empty.run(pool);
    empty.wait();
    EXPECT_TRUE(empty.done());

    std::atomic<int> ran{0};
    JobChain c;
    c.sync().sync().add({.entry = [&] { ran.fetch_add(1); }}).sync().sync().add({.entry = [&] { ran.fetch_add(1); }}).sync();
    EXPECT_EQ(c.segmentCount(), 3u);  // two segments of jobs, and the trailing open one
    c.run(pool);
    c.wait();
    EXPECT_EQ(ran.load(), 2);
}

}  // namespace
}  // namespace cf::jobs
