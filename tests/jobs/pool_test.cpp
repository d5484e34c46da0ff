// SpuPool: every job runs exactly once, dependencies and order, failures, thread names, sleeping
// waiters and shutdown. Synchronisation is by counters, gates and hooks, never by sleeping.
#include "jobs/spu_pool.h"

#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.h"

namespace cf::jobs {
namespace {

using testing::allStrategies;
using testing::Arrivals;
using testing::Gate;
using testing::SpuHold;

struct SweepParam {
    Strategy strategy;
    int spus;
};

std::string sweepName(const ::testing::TestParamInfo<SweepParam>& info) {
    return std::string(strategyName(info.param.strategy)) + "_" + std::to_string(info.param.spus) + "spu";
}

std::vector<SweepParam> fullSweep() {
    std::vector<SweepParam> v;
    for (Strategy s : allStrategies())
        for (int n = 1; n <= kMaxSpus; ++n) v.push_back({s, n});
    return v;
}

class PoolSweep : public ::testing::TestWithParam<SweepParam> {};

// Each top-level job also submits a child from inside the pool (the SPU-local path), and every
// tenth job waits on a counter of earlier jobs (the parked path). Counts every execution.
TEST_P(PoolSweep, EveryJobRunsExactlyOnce) {
    constexpr int kTop = 1500;
    constexpr int kTotal = 2 * kTop;
    SpuPool pool({.spus = GetParam().spus, .strategy = GetParam().strategy});
    auto runs = std::make_unique<std::atomic<int>[]>(kTotal);
    std::atomic<int> wrongSpu{0};
    DependencyCounter all;
    DependencyCounter early;
    struct Shared {
        std::atomic<int>* runs;
        std::atomic<int>* wrongSpu;
        DependencyCounter* all;
        int spus;
    } shared{runs.get(), &wrongSpu, &all, GetParam().spus};

    for (int i = 0; i < kTop; ++i) {
        JobDesc job{.name = "top", .entry = [s = &shared, i](JobContext& ctx) {
                        s->runs[i].fetch_add(1, std::memory_order_relaxed);
                        if (ctx.spu() < 0 || ctx.spu() >= s->spus || SpuPool::currentSpu() != ctx.spu())
                            s->wrongSpu->fetch_add(1);
                        ctx.pool().submit({.entry = [s, i] { s->runs[kTop + i].fetch_add(1, std::memory_order_relaxed); }},
                                          {.signal = s->all});
                    }};
        if (i < kTop / 10)
            pool.submit(std::move(job), {.signal = &early});
        else if (i % 10 == 0)
            pool.submit(std::move(job), {.signal = &all, .waitFor = &early});
        else
            pool.submit(std::move(job), {.signal = &all});
    }
    early.wait();
    all.wait();

    int total = 0;
    for (int i = 0; i < kTotal; ++i) {
        EXPECT_EQ(runs[i].load(), 1) << "job " << i;
        total += runs[i].load();
    }
    EXPECT_EQ(total, kTotal);
    EXPECT_EQ(wrongSpu.load(), 0);
    const SpuStats t = pool.stats().total();
    EXPECT_EQ(t.jobsRun, static_cast<uint64_t>(kTotal));
    EXPECT_EQ(t.jobsFailed, 0u);
    EXPECT_EQ(t.jobsSkipped, 0u);
    EXPECT_EQ(pool.stats().spu.size(), static_cast<size_t>(GetParam().spus));
}

INSTANTIATE_TEST_SUITE_P(AllStrategiesAndSpuCounts, PoolSweep, ::testing::ValuesIn(fullSweep()), sweepName);

TEST(SpuPool, WorkersAreNamedSpuN) {
    SpuPool pool({.spus = 6});
    std::mutex mutex;
    std::vector<std::string> mismatches;
    std::set<int> seen;
    DependencyCounter done;
    for (int i = 0; i < 600; ++i) {
        pool.submit({.entry = [&](JobContext& ctx) {
                         char name[32] = {};
                         pthread_getname_np(pthread_self(), name, sizeof name);
                         std::lock_guard lock(mutex);
                         seen.insert(ctx.spu());
                         if (std::string(name) != "SPU" + std::to_string(ctx.spu())) mismatches.push_back(name);
                     }},
                    {.signal = &done});
    }
    done.wait();
    EXPECT_TRUE(mismatches.empty()) << mismatches.front();
    EXPECT_FALSE(seen.empty());
}

TEST(SpuPool, DependencyOrderAcrossStrategies) {
    for (Strategy s : allStrategies()) {
        SCOPED_TRACE(std::string(strategyName(s)));
        SpuPool pool({.spus = 4, .strategy = s});
        // A diamond: a -> {b1..b8} -> c, then a chain of 50 links.
        std::atomic<int> aDone{0}, bDone{0}, violations{0};
        DependencyCounter ca, cb, cc;
        pool.submit({.entry = [&] { aDone.store(1); }}, {.signal = &ca});
        for (int i = 0; i < 8; ++i)
            pool.submit({.entry = [&] {
                             if (aDone.load() != 1) violations.fetch_add(1);
                             bDone.fetch_add(1);
                         }},
                        {.signal = &cb, .waitFor = &ca});
        pool.submit({.entry = [&] {
                         if (bDone.load() != 8) violations.fetch_add(1);
                     }},
                    {.signal = &cc, .waitFor = &cb});
        constexpr int kLinks = 50;
        std::vector<DependencyCounter> links(kLinks);
        std::atomic<int> next{0};
        for (int i = 0; i < kLinks; ++i)
            pool.submit({.entry = [&next, &violations, i] {
                             if (next.load() != i) violations.fetch_add(1);
                             next.store(i + 1);
                         }},
                        {.signal = &links[static_cast<size_t>(i)],
                         .waitFor = i == 0 ? &cc : &links[static_cast<size_t>(i - 1)]});
        links.back().wait();
        EXPECT_EQ(violations.load(), 0);
        EXPECT_EQ(next.load(), kLinks);
    }
}

TEST(SpuPool, FifoRunsInSubmissionOrderOnOneSpu) {
    SpuPool pool({.spus = 1, .strategy = Strategy::kFifo});
    SpuHold hold;
    hold.hold(pool, 1);
    std::vector<int> order;
    DependencyCounter done;
    for (int i = 0; i < 100; ++i) pool.submit({.entry = [&order, i] { order.push_back(i); }}, {.signal = &done});
    hold.release();
    done.wait();
    ASSERT_EQ(order.size(), 100u);
    EXPECT_TRUE(std::is_sorted(order.begin(), order.end()));
}

// Queued behind a holder, jobs of mixed priority run strictly by level, FIFO within a level.
TEST(SpuPool, HigherPriorityAlwaysFirst) {
    SpuPool pool({.spus = 1, .strategy = Strategy::kPriority});
    SpuHold hold;
    hold.hold(pool, 1);
    std::vector<std::pair<int, int>> order;  // (level, sequence)
    DependencyCounter done;
    const Priority levels[] = {Priority::kLow, Priority::kHigh, Priority::kNormal};
    for (int i = 0; i < 90; ++i) {
        const Priority p = levels[(i * 7) % 3];
        pool.submit({.entry = [&order, p, i] { order.emplace_back(static_cast<int>(p), i); }, .priority = p},
                    {.signal = &done});
    }
    hold.release();
    done.wait();
    ASSERT_EQ(order.size(), 90u);
    EXPECT_TRUE(std::is_sorted(order.begin(), order.end())) << "a lower level ran before a higher one";
    EXPECT_EQ(order.front().first, static_cast<int>(Priority::kHigh));
    EXPECT_EQ(order.back().first, static_cast<int>(Priority::kLow));
}

// With several SPUs, a low job is taken only once no high job is queued. When a low job starts,
// every high job has been taken, and all but those still between "taken" and "started" on the
// other SPUs have started.
TEST(SpuPool, PriorityHoldsWithSeveralSpus) {
    constexpr int kSpus = 3, kEach = 30;
    SpuPool pool({.spus = kSpus, .strategy = Strategy::kPriority});
    SpuHold hold;
    hold.hold(pool, kSpus);
    std::atomic<int> highStarted{0};
    std::atomic<int> minHighSeenByLow{kEach};
    DependencyCounter done;
    for (int i = 0; i < 2 * kEach; ++i) {
        const bool high = i % 2 == 1;
        pool.submit({.entry = [&, high] {
                         if (high) {
                             highStarted.fetch_add(1);
                         } else {
                             const int seen = highStarted.load();
                             int cur = minHighSeenByLow.load();
                             while (seen < cur && !minHighSeenByLow.compare_exchange_weak(cur, seen)) {
                             }
                         }
                     },
                     .priority = high ? Priority::kHigh : Priority::kLow},
                    {.signal = &done});
    }
    hold.release();
    done.wait();
    EXPECT_EQ(highStarted.load(), kEach);
    EXPECT_GE(minHighSeenByLow.load(), kEach - (kSpus - 1));
}

TEST(SpuPool, ThrowingJobReportsToWaiterAndPoolKeepsRunning) {
    for (Strategy s : allStrategies()) {
        SCOPED_TRACE(std::string(strategyName(s)));
        SpuPool pool({.spus = 3, .strategy = s});
        DependencyCounter bad;
        DependencyCounter dependent;
        std::atomic<int> dependentRan{0};
        pool.submit({.name = "boom", .entry = [] { throw std::runtime_error("boom at frame 7"); }}, {.signal = &bad});
        pool.submit({.entry = [&] { dependentRan.fetch_add(1); }}, {.signal = &dependent, .waitFor = &bad});
        try {
            bad.wait();
            ADD_FAILURE() << "wait() should rethrow the job's exception";
        } catch (const std::runtime_error& e) {
            EXPECT_STREQ(e.what(), "boom at frame 7");
        }
        // The dependent is skipped and passes the same error on.
        const std::exception_ptr e = dependent.waitNoThrow();
        ASSERT_TRUE(e);
        EXPECT_THROW(std::rethrow_exception(e), std::runtime_error);
        EXPECT_EQ(dependentRan.load(), 0);

        // The pool still works, and the error stays on the counter until reset().
        DependencyCounter fine;
        std::atomic<int> ran{0};
        for (int i = 0; i < 100; ++i) pool.submit({.entry = [&] { ran.fetch_add(1); }}, {.signal = &fine});
        fine.wait();
        EXPECT_EQ(ran.load(), 100);
        EXPECT_TRUE(bad.error());
        bad.reset();
        EXPECT_FALSE(bad.error());
        EXPECT_NO_THROW(bad.wait());

        const SpuStats t = pool.stats().total();
        EXPECT_EQ(t.jobsFailed, 1u);
        EXPECT_EQ(t.jobsSkipped, 1u);
    }
}

TEST(SpuPool, ErrorWithoutCounterIsKeptAsUnobserved) {
    SpuPool pool({.spus = 2});
    pool.submit({.entry = [] { throw std::logic_error("nobody waits for me"); }});
    pool.shutdown();
    const std::exception_ptr e = pool.takeUnobservedError();
    ASSERT_TRUE(e);
    EXPECT_THROW(std::rethrow_exception(e), std::logic_error);
    EXPECT_FALSE(pool.takeUnobservedError());
}

// Reads the scheduler state of a thread of this process: 'S' is an interruptible sleep.
char threadState(pid_t tid) {
    std::ifstream f("/proc/self/task/" + std::to_string(tid) + "/stat");
    std::string line;
    std::getline(f, line);
    const size_t close = line.rfind(')');
    return close == std::string::npos || close + 2 >= line.size() ? '?' : line[close + 2];
}

// A PPU thread waiting for a long job goes to sleep instead of spinning, and so do idle SPUs.
TEST(SpuPool, WaitingThreadsSleep) {
    SpuPool pool({.spus = 2});
    Gate gate;
    Arrivals started;
    DependencyCounter c;
    pool.submit({.entry = [&] {
                     started.arrive();
                     gate.waitOpen();
                 }},
                {.signal = &c});
    started.waitFor(1);
    std::atomic<pid_t> waiterTid{0};
    std::thread waiter([&] {
        waiterTid.store(static_cast<pid_t>(syscall(SYS_gettid)));
        c.wait();
    });
    while (waiterTid.load() == 0) std::this_thread::yield();
    // Poll the thread's state (not a timing assumption: it must reach 'S' or the test times out).
    const pid_t tid = waiterTid.load();
    while (threadState(tid) != 'S') std::this_thread::yield();
    EXPECT_EQ(c.pending(), 1u);
    gate.open();
    waiter.join();
    EXPECT_TRUE(c.done());
}

// An entry with a non-trivial capture is moved, copied (chains re-run) and destroyed exactly
// once, and before the waiter hears that the job ended.
TEST(SpuPool, EntryCapturesAreReleasedBeforeTheWaiterWakes) {
    SpuPool pool({.spus = 2});
    auto token = std::make_shared<int>(7);
    std::atomic<int> sum{0};
    DependencyCounter done;
    for (int i = 0; i < 50; ++i)
        pool.submit({.entry = [token, &sum] { sum.fetch_add(*token); }}, {.signal = &done});
    done.wait();
    EXPECT_EQ(sum.load(), 350);
    EXPECT_EQ(token.use_count(), 1) << "a job's captures outlived its completion";

    JobEntry a = [token, &sum] { sum.fetch_add(*token); };
    JobEntry b = a;             // copy
    JobEntry c = std::move(a);  // move
    EXPECT_FALSE(a);
    EXPECT_EQ(token.use_count(), 3);
    c = b;  // copy-assign over a live entry destroys the old one
    EXPECT_EQ(token.use_count(), 3);
    b.reset();
    c.reset();
    EXPECT_EQ(token.use_count(), 1);
}

TEST(SpuPool, CurrentSpuOutsideThePool) { EXPECT_EQ(SpuPool::currentSpu(), -1); }

TEST(SpuPool, StrategyNamesRoundTrip) {
    for (Strategy s : allStrategies()) EXPECT_EQ(parseStrategy(strategyName(s)), s);
    EXPECT_FALSE(parseStrategy("lifo").has_value());
}

// --- shutdown --------------------------------------------------------------------------------

struct ShutdownCase {
    Strategy strategy;
    ShutdownMode mode;
};

class ShutdownTest : public ::testing::TestWithParam<ShutdownCase> {};

// Every SPU is held while 200 jobs queue and 50 more wait on them; shutdown begins (the hook
// says so) and only then are the holders released.
TEST_P(ShutdownTest, WithQueuedWork) {
    constexpr int kSpus = 2, kQueued = 200, kParked = 50;
    Arrivals shutdownStarted;
    PoolOptions o{.spus = kSpus, .strategy = GetParam().strategy};
    o.hooks.onShutdownStarted = [&] { shutdownStarted.arrive(); };
    SpuPool pool(std::move(o));
    SpuHold hold;
    hold.hold(pool, kSpus);

    std::atomic<int> ran{0};
    DependencyCounter queued, parked;
    for (int i = 0; i < kQueued; ++i) pool.submit({.entry = [&] { ran.fetch_add(1); }}, {.signal = &queued});
    for (int i = 0; i < kParked; ++i)
        pool.submit({.entry = [&] { ran.fetch_add(1); }}, {.signal = &parked, .waitFor = &queued});

    std::thread stopper([&] { pool.shutdown(GetParam().mode); });
    shutdownStarted.waitFor(1);
    hold.gate.open();
    stopper.join();

    EXPECT_TRUE(hold.done.done());
    EXPECT_TRUE(queued.done());
    EXPECT_TRUE(parked.done());
    const SpuStats t = pool.stats().total();
    if (GetParam().mode == ShutdownMode::kDrain) {
        EXPECT_EQ(ran.load(), kQueued + kParked);
        EXPECT_FALSE(queued.error());
        EXPECT_FALSE(parked.error());
        EXPECT_EQ(t.jobsSkipped, 0u);
    } else {
        EXPECT_EQ(ran.load(), 0);
        EXPECT_THROW(queued.wait(), JobCancelled);
        EXPECT_THROW(parked.wait(), JobCancelled);
        EXPECT_EQ(t.jobsSkipped, static_cast<uint64_t>(kQueued + kParked));
        EXPECT_FALSE(hold.done.error()) << "jobs already running finish normally";
    }
}

INSTANTIATE_TEST_SUITE_P(DrainAndCancel, ShutdownTest,
                         ::testing::Values(ShutdownCase{Strategy::kFifo, ShutdownMode::kDrain},
                                           ShutdownCase{Strategy::kWorkStealing, ShutdownMode::kDrain},
                                           ShutdownCase{Strategy::kPriority, ShutdownMode::kDrain},
                                           ShutdownCase{Strategy::kFifo, ShutdownMode::kCancel},
                                           ShutdownCase{Strategy::kWorkStealing, ShutdownMode::kCancel},
                                           ShutdownCase{Strategy::kPriority, ShutdownMode::kCancel}),
                         [](const ::testing::TestParamInfo<ShutdownCase>& p) {
                             return std::string(strategyName(p.param.strategy)) +
                                    (p.param.mode == ShutdownMode::kDrain ? "_drain" : "_cancel");
                         });

// Drain waits for jobs parked on a counter that someone outside still holds, until it is
// signalled.
TEST(SpuPoolShutdown, DrainWaitsForParkedJobsUntilTheirCounterIsSignalled) {
    Arrivals shutdownStarted;
    PoolOptions o{.spus = 3};
    o.hooks.onShutdownStarted = [&] { shutdownStarted.arrive(); };
    SpuPool pool(std::move(o));
    DependencyCounter gate, done;
    gate.add(1);
    std::atomic<int> ran{0};
    for (int i = 0; i < 20; ++i) pool.submit({.entry = [&] { ran.fetch_add(1); }}, {.signal = &done, .waitFor = &gate});
    std::thread stopper([&] { pool.shutdown(ShutdownMode::kDrain); });
    shutdownStarted.waitFor(1);
    EXPECT_EQ(ran.load(), 0);
    gate.signal();
    stopper.join();
    EXPECT_EQ(ran.load(), 20);
    EXPECT_TRUE(done.done());
}

// The destructor drains: the hook opens the gate the queued jobs wait behind.
TEST(SpuPoolShutdown, DestructorDrainsQueuedWork) {
    std::atomic<int> ran{0};
    DependencyCounter done;
    Gate gate;
    {
        PoolOptions o{.spus = 2, .strategy = Strategy::kWorkStealing};
        o.hooks.onShutdownStarted = [&] { gate.open(); };
        SpuPool pool(std::move(o));
        for (int i = 0; i < 500; ++i)
            pool.submit({.entry = [&] {
                             gate.waitOpen();
                             ran.fetch_add(1);
                         }},
                        {.signal = &done});
    }
    EXPECT_EQ(ran.load(), 500);
    EXPECT_TRUE(done.done());
}

TEST(SpuPoolShutdown, ShutdownIsIdempotentAndJobsMaySubmitWhileDraining) {
    SpuPool pool({.spus = 2});
    std::atomic<int> ran{0};
    DependencyCounter done;
    // Each job submits the next: the drain must follow the whole chain.
    struct Link {
        static void run(JobContext& ctx, std::atomic<int>* ran, DependencyCounter* done, int left) {
            ran->fetch_add(1);
            if (left > 0)
                ctx.pool().submit({.entry = [ran, done, left](JobContext& c) { run(c, ran, done, left - 1); }},
                                  {.signal = done});
        }
    };
    pool.submit({.entry = [&](JobContext& ctx) { Link::run(ctx, &ran, &done, 99); }}, {.signal = &done});
    pool.shutdown();
    pool.shutdown();
    EXPECT_EQ(ran.load(), 100);
}

void submitAfterShutdown() {
    SpuPool pool({.spus = 1});
    pool.shutdown();
    pool.submit({.entry = [] {}});
}

void waitInsideAJob() {
    SpuPool pool({.spus = 1});
    DependencyCounter inner, outer;
    inner.add(1);
    pool.submit({.entry = [&] { inner.wait(); }}, {.signal = &outer});
    outer.wait();
}

void tooManySpus() { SpuPool pool({.spus = 7}); }

TEST(SpuPoolDeathTest, SubmitAfterShutdownIsAProgrammerError) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(submitAfterShutdown(), "after shutdown");
}

TEST(SpuPoolDeathTest, WaitInsideAJobIsAProgrammerError) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(waitInsideAJob(), "inside a job");
}

TEST(SpuPoolDeathTest, SpuCountIsChecked) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(tooManySpus(), "1 to 6 SPUs");
}

}  // namespace
}  // namespace cf::jobs
