// SpuPool: every job runs exactly once, dependencies and order, failures, thread names, sleeping
// waiters and shutdown. Synchronisation is by counters, gates and hooks, never by sleeping.
#include "jobs/spu_pool.h"

#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <array>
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

// Job lists from outside and from inside jobs, some parked on a counter as a whole, and jobs
// that wait inside the pool for the lists they submitted: every job runs exactly once.
TEST_P(PoolSweep, EveryListJobRunsExactlyOnce) {
    constexpr int kLists = 40;
    constexpr int kPerList = 25;
    constexpr int kOuter = kLists * kPerList;
    constexpr int kTotal = 2 * kOuter;
    SpuPool pool({.spus = GetParam().spus, .strategy = GetParam().strategy});
    auto runs = std::make_unique<std::atomic<int>[]>(kTotal);
    std::atomic<int> unfinishedChildren{0};
    struct Shared {
        std::atomic<int>* runs;
        std::atomic<int>* unfinishedChildren;
    } shared{runs.get(), &unfinishedChildren};
    DependencyCounter gate, all;
    gate.add(1);  // holds the parked lists until everything is submitted
    for (int l = 0; l < kLists; ++l) {
        std::vector<JobDesc> list;
        for (int j = 0; j < kPerList; ++j) {
            const int i = l * kPerList + j;
            list.push_back({.entry = [s = &shared, i](JobContext& ctx) {
                s->runs[i].fetch_add(1, std::memory_order_relaxed);
                // Every other job forks a one-job list and joins it before it returns.
                if (i % 2 != 0) return;
                DependencyCounter child;
                const JobDesc one[] = {{.entry = [s, i] { s->runs[kOuter + i].fetch_add(1, std::memory_order_relaxed); }}};
                ctx.pool().submitList(one, {.signal = &child});
                child.wait();
                if (s->runs[kOuter + i].load(std::memory_order_relaxed) != 1) s->unfinishedChildren->fetch_add(1);
            }});
        }
        pool.submitList(list, {.signal = &all, .waitFor = l % 3 == 0 ? &gate : nullptr});
    }
    gate.signal();
    all.wait();
    for (int i = 0; i < kOuter; ++i) {
        EXPECT_EQ(runs[i].load(), 1) << "job " << i;
        EXPECT_EQ(runs[kOuter + i].load(), i % 2 == 0 ? 1 : 0) << "child of job " << i;
    }
    EXPECT_EQ(unfinishedChildren.load(), 0);
    EXPECT_EQ(pool.stats().total().jobsRun, static_cast<uint64_t>(kOuter + kOuter / 2));
}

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

TEST(SpuPool, FifoRunsAListInOrderOnOneSpu) {
    SpuPool pool({.spus = 1, .strategy = Strategy::kFifo});
    SpuHold hold;
    hold.hold(pool, 1);
    std::vector<int> order;
    std::vector<JobDesc> list;
    for (int i = 0; i < 100; ++i) list.push_back({.entry = [&order, i] { order.push_back(i); }});
    DependencyCounter done;
    pool.submitList(std::span<const JobDesc>(list).first(40), {.signal = &done});
    pool.submit({.entry = [&order] { order.push_back(40); }}, {.signal = &done});
    pool.submitList(std::span<const JobDesc>(list).subspan(41), {.signal = &done});
    EXPECT_EQ(done.pending(), 100u);
    hold.release();
    done.wait();
    ASSERT_EQ(order.size(), 100u);
    EXPECT_TRUE(std::is_sorted(order.begin(), order.end()));
}

// One list of mixed priorities queued behind a holder runs by level, in list order within one.
TEST(SpuPool, PriorityListRunsByLevel) {
    SpuPool pool({.spus = 1, .strategy = Strategy::kPriority});
    SpuHold hold;
    hold.hold(pool, 1);
    std::vector<std::pair<int, int>> order;  // (level, index)
    std::vector<JobDesc> list;
    for (int i = 0; i < 60; ++i) {
        const auto p = static_cast<Priority>(i * 7 % kPriorityLevels);
        list.push_back({.entry = [&order, p, i] { order.emplace_back(static_cast<int>(p), i); }, .priority = p});
    }
    DependencyCounter done;
    pool.submitList(list, {.signal = &done});
    hold.release();
    done.wait();
    ASSERT_EQ(order.size(), 60u);
    EXPECT_TRUE(std::is_sorted(order.begin(), order.end()));
}

// A list parked on a counter that fails is skipped as a whole, each job passing the error on.
TEST(SpuPool, ListParkedOnAFailedCounterIsSkipped) {
    for (bool parkedFirst : {true, false}) {
        SpuPool pool({.spus = 2});
        DependencyCounter upstream, downstream;
        std::atomic<int> ran{0};
        const std::vector<JobDesc> list(10, JobDesc{.entry = [&ran] { ran.fetch_add(1); }});
        auto fail = [&] {
            pool.submit({.entry = [] { throw std::runtime_error("upstream broke"); }}, {.signal = &upstream});
            EXPECT_THROW(upstream.wait(), std::runtime_error);
        };
        if (parkedFirst) {
            upstream.add(1);  // held open so the list parks
            pool.submitList(list, {.signal = &downstream, .waitFor = &upstream});
            upstream.setError(std::make_exception_ptr(std::runtime_error("upstream broke")));
            upstream.signal();
        } else {
            fail();
            pool.submitList(list, {.signal = &downstream, .waitFor = &upstream});
        }
        EXPECT_THROW(downstream.wait(), std::runtime_error);
        EXPECT_EQ(ran.load(), 0);
        EXPECT_EQ(pool.stats().total().jobsSkipped, 10u);
    }
}

// Under work stealing, jobs another SPU steals run in the order they were submitted: the
// submitting job holds its SPU, so only the thief can run its list.
TEST(SpuPool, StolenListKeepsItsOrder) {
    SpuPool pool({.spus = 2, .strategy = Strategy::kWorkStealing});
    Gate gate;
    struct Run {
        std::mutex mutex;
        std::vector<std::pair<int, int>> order;  // (job, SPU)
        int rootSpu = -1;
    } run;
    DependencyCounter list, root;
    list.add(1);  // held until the list is submitted, so wait() below waits for it
    pool.submit({.entry = [&gate, &run, &list](JobContext& ctx) {
                     run.rootSpu = ctx.spu();
                     std::vector<JobDesc> jobs;
                     for (int i = 0; i < 4; ++i)
                         jobs.push_back({.entry = [&run, i](JobContext& c) {
                             std::lock_guard lock(run.mutex);
                             run.order.emplace_back(i, c.spu());
                         }});
                     ctx.pool().submitList(jobs, {.signal = &list});
                     list.signal();
                     gate.waitOpen();
                 }},
                {.signal = &root});
    list.wait();
    gate.open();
    root.wait();
    const int thief = 1 - run.rootSpu;
    EXPECT_EQ(run.order, (std::vector<std::pair<int, int>>{{0, thief}, {1, thief}, {2, thief}, {3, thief}}));
}

// On one SPU nobody else can run a job's children: the SPU runs them while the job waits.
TEST(SpuPool, WaitInsideAJobRunsOtherJobsOnThatSpu) {
    for (Strategy strategy : allStrategies()) {
        SpuPool pool({.spus = 1, .strategy = strategy});
        struct Shared {
            std::atomic<int> childRuns{0};
            std::atomic<int> otherThread{0};
            int seenAfterWait = -1;
            bool childErrorSeen = false;
        } shared;
        DependencyCounter root;
        pool.submit({.entry = [s = &shared](JobContext& ctx) {
                         const pthread_t self = pthread_self();
                         DependencyCounter children;
                         for (int i = 0; i < 50; ++i)
                             ctx.pool().submit({.entry = [s, self] {
                                                   if (!pthread_equal(self, pthread_self())) s->otherThread.fetch_add(1);
                                                   s->childRuns.fetch_add(1);
                                               }},
                                               {.signal = &children});
                         children.wait();
                         s->seenAfterWait = s->childRuns.load();
                         // A child's failure reaches the job that waits for it.
                         DependencyCounter failing;
                         ctx.pool().submit({.entry = [] { throw std::runtime_error("child broke"); }}, {.signal = &failing});
                         try {
                             failing.wait();
                         } catch (const std::runtime_error&) {
                             s->childErrorSeen = true;
                         }
                     }},
                    {.signal = &root});
        root.wait();
        EXPECT_EQ(shared.seenAfterWait, 50) << strategyName(strategy);
        EXPECT_EQ(shared.otherThread.load(), 0);
        EXPECT_TRUE(shared.childErrorSeen);
    }
}

// Fork/join nested four deep inside jobs: every leaf runs, on one SPU and on several.
TEST(SpuPool, NestedWaitsInsideJobs) {
    for (int spus : {1, 2, 6}) {
        SpuPool pool({.spus = spus});
        std::atomic<int> leaves{0};
        struct Node {
            static void run(JobContext& ctx, std::atomic<int>* leaves, int depth) {
                if (depth == 0) {
                    leaves->fetch_add(1);
                    return;
                }
                DependencyCounter kids;
                for (int k = 0; k < 3; ++k)
                    ctx.pool().submit({.entry = [leaves, depth](JobContext& c) { run(c, leaves, depth - 1); }},
                                      {.signal = &kids});
                kids.wait();
            }
        };
        DependencyCounter root;
        pool.submit({.entry = [l = &leaves](JobContext& ctx) { Node::run(ctx, l, 4); }}, {.signal = &root});
        root.wait();
        EXPECT_EQ(leaves.load(), 81) << spus << " SPUs";
    }
}

// Strict jobs that run while a strict job waits on its SPU get a local store of their own: the
// waiting job's input copy is intact afterwards, and every job's output is its own.
TEST(SpuPool, StrictJobsRunWhileOneWaitsKeepTheirLocalStores) {
    constexpr uint32_t kBytes = 4096;
    struct alignas(128) Block {
        std::array<uint8_t, kBytes> bytes;
    };
    std::vector<Block> in(5), out(5);
    for (size_t b = 0; b < in.size(); ++b)
        for (uint32_t i = 0; i < kBytes; ++i) in[b].bytes[i] = static_cast<uint8_t>(b * 40 + i % 13);
    SpuPool pool({.spus = 1, .defaultMode = ExecMode::kStrict});
    struct Shared {
        std::vector<Block>* in;
        std::vector<Block>* out;
    } shared{&in, &out};
    auto copyJob = [](JobContext& ctx) {
        auto src = ctx.inputAs<uint8_t>(0);
        auto dst = ctx.outputAs<uint8_t>(0);
        std::copy(src.begin(), src.end(), dst.begin());
    };
    DependencyCounter root;
    pool.submit({.name = "outer",
                 .entry = [s = &shared, copyJob](JobContext& ctx) {
                     DependencyCounter kids;
                     for (size_t b = 1; b < s->in->size(); ++b)
                         ctx.pool().submit({.entry = copyJob,
                                            .inputs = {{&(*s->in)[b], kBytes}},
                                            .outputs = {{&(*s->out)[b], kBytes}}},
                                           {.signal = &kids});
                     kids.wait();
                     copyJob(ctx);  // after the wait: the local-store copy of input 0 must be intact
                 },
                 .inputs = {{&in[0], kBytes}},
                 .outputs = {{&out[0], kBytes}}},
                {.signal = &root});
    root.wait();
    for (size_t b = 0; b < in.size(); ++b) EXPECT_EQ(in[b].bytes, out[b].bytes) << "block " << b;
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

void listWithoutEntry() {
    SpuPool pool({.spus = 1});
    std::vector<JobDesc> list(3, JobDesc{.entry = [] {}});
    list[1] = JobDesc{.name = "hollow"};
    pool.submitList(list);
}

void tooManySpus() { SpuPool pool({.spus = 7}); }

TEST(SpuPoolDeathTest, SubmitAfterShutdownIsAProgrammerError) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(submitAfterShutdown(), "after shutdown");
}

TEST(SpuPoolDeathTest, ListJobWithoutEntryIsAProgrammerError) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(listWithoutEntry(), "'hollow' has no entry point");
}

TEST(SpuPoolDeathTest, SpuCountIsChecked) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    EXPECT_DEATH(tooManySpus(), "1 to 6 SPUs");
}

}  // namespace
}  // namespace cf::jobs
