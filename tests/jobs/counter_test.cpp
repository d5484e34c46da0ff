// DependencyCounter on its own: counting, waking, reuse, errors, parked jobs.
#include "jobs/counter.h"

#include <atomic>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "jobs/spu_pool.h"
#include "test_util.h"

namespace cf::jobs {
namespace {

TEST(DependencyCounter, StartsDone) {
    DependencyCounter c;
    EXPECT_TRUE(c.done());
    EXPECT_EQ(c.pending(), 0u);
    EXPECT_NO_THROW(c.wait());
    EXPECT_FALSE(c.error());
}

TEST(DependencyCounter, CountsDownAndWakesEveryWaiter) {
    DependencyCounter c;
    c.add(3);
    EXPECT_FALSE(c.done());
    EXPECT_EQ(c.pending(), 3u);
    std::atomic<int> woke{0};
    std::vector<std::thread> waiters;
    for (int i = 0; i < 4; ++i)
        waiters.emplace_back([&] {
            c.wait();
            woke.fetch_add(1);
        });
    c.signal();
    c.signal();
    EXPECT_EQ(woke.load(), 0) << "released before reaching zero";
    EXPECT_EQ(c.pending(), 1u);
    c.signal();
    for (std::thread& t : waiters) t.join();
    EXPECT_EQ(woke.load(), 4);
    EXPECT_TRUE(c.done());
}

TEST(DependencyCounter, IsReusable) {
    SpuPool pool({.spus = 2});
    DependencyCounter c;
    for (int round = 0; round < 50; ++round) {
        std::atomic<int> ran{0};
        for (int i = 0; i < 10; ++i) pool.submit({.entry = [&] { ran.fetch_add(1); }}, {.signal = &c});
        c.wait();
        EXPECT_EQ(ran.load(), 10) << "round " << round;
    }
}

TEST(DependencyCounter, KeepsTheFirstError) {
    DependencyCounter c;
    c.add(2);
    c.setError(std::make_exception_ptr(std::runtime_error("first")));
    c.signal();
    c.setError(std::make_exception_ptr(std::runtime_error("second")));
    c.signal();
    try {
        c.wait();
        FAIL() << "expected the recorded error";
    } catch (const std::runtime_error& e) {
        EXPECT_STREQ(e.what(), "first");
    }
    c.reset();
    EXPECT_NO_THROW(c.wait());
}

// A gate held with add() releases jobs parked on it, in submission order (one SPU, FIFO).
TEST(DependencyCounter, GateReleasesParkedJobsInOrder) {
    SpuPool pool({.spus = 1, .strategy = Strategy::kFifo});
    DependencyCounter gate, done;
    gate.add(1);
    std::vector<int> order;
    for (int i = 0; i < 20; ++i) pool.submit({.entry = [&order, i] { order.push_back(i); }}, {.signal = &done, .waitFor = &gate});
    EXPECT_EQ(done.pending(), 20u);
    EXPECT_TRUE(order.empty());
    gate.signal();
    done.wait();
    ASSERT_EQ(order.size(), 20u);
    for (int i = 0; i < 20; ++i) EXPECT_EQ(order[static_cast<size_t>(i)], i);
}

// A job submitted after its dependency finished runs at once, and inherits a recorded error.
TEST(DependencyCounter, WaitingOnAFinishedCounter) {
    SpuPool pool({.spus = 2});
    DependencyCounter okDep, badDep, a, b;
    pool.submit({.entry = [] {}}, {.signal = &okDep});
    pool.submit({.entry = [] { throw std::runtime_error("dep failed"); }}, {.signal = &badDep});
    okDep.wait();
    EXPECT_THROW(badDep.wait(), std::runtime_error);
    std::atomic<int> ran{0};
    pool.submit({.entry = [&] { ran.fetch_add(1); }}, {.signal = &a, .waitFor = &okDep});
    pool.submit({.entry = [&] { ran.fetch_add(10); }}, {.signal = &b, .waitFor = &badDep});
    a.wait();
    EXPECT_THROW(b.wait(), std::runtime_error);
    EXPECT_EQ(ran.load(), 1);
}

TEST(DependencyCounterDeathTest, SignalBelowZero) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(DependencyCounter().signal(), "below zero");
}

}  // namespace
}  // namespace cf::jobs
