// Randomized stress: several producer threads submit a random dependency graph with injected
// failures and jobs that submit children, then every property is checked against a model
// computed from the same random choices. Seed: CELLFRAME_STRESS_SEED (default fixed).
#include <atomic>
#include <cstdlib>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "jobs/spu_pool.h"

namespace cf::jobs {
namespace {

uint64_t baseSeed() {
    const char* env = std::getenv("CELLFRAME_STRESS_SEED");
    return env != nullptr ? std::strtoull(env, nullptr, 10) : 20090227;  // Killzone 2's release date
}

struct StressParam {
    Strategy strategy;
    int spus;
    uint32_t spinNs;
};

// One random graph. Jobs are grouped (1-4 consecutive jobs share a counter); a job may wait on
// an earlier group; 2% of jobs throw; 10% of the others submit one child that signals their
// group. Job j is submitted by producer j % kProducers, so dependencies cross producers.
struct Graph {
    static constexpr int kProducers = 4;
    int jobs = 0;
    std::vector<int> group;      // job -> group
    std::vector<int> dependsOn;  // job -> group it waits on, or -1
    std::vector<char> throws, spawns;
    std::vector<int> groupFirst, groupSize;

    Graph(int n, uint64_t seed) : jobs(n), group(n), dependsOn(n, -1), throws(n), spawns(n) {
        std::mt19937_64 rng(seed);
        int g = -1;
        for (int j = 0, left = 0; j < n; ++j) {
            if (left == 0) {
                ++g;
                left = static_cast<int>(rng() % 4) + 1;
                groupFirst.push_back(j);
                groupSize.push_back(0);
            }
            --left;
            group[at(j)] = g;
            ++groupSize[at(g)];
            if (g > 0 && rng() % 10 < 7) dependsOn[at(j)] = g - 1 - static_cast<int>(rng() % static_cast<uint64_t>(std::min(g, 48)));
            throws[at(j)] = rng() % 50 == 0;
            spawns[at(j)] = !throws[at(j)] && rng() % 10 == 0;
        }
    }
    int groups() const { return static_cast<int>(groupSize.size()); }
    static size_t at(int i) { return static_cast<size_t>(i); }
};

// Shared by the jobs of one round.
struct Round {
    const Graph* graph;
    std::vector<DependencyCounter>* counters;
    std::atomic<int>* ran;
    std::atomic<char>* finished;
    std::atomic<int>* childRan;
    std::atomic<int>* orderViolations;
};

void runJob(const Round* r, int j, JobContext& jc) {
    const Graph& g = *r->graph;
    r->ran[j].fetch_add(1, std::memory_order_relaxed);
    // Everything in the group this job waits for has finished, children included.
    if (const int d = g.dependsOn[Graph::at(j)]; d >= 0) {
        for (int k = g.groupFirst[Graph::at(d)]; k < g.groupFirst[Graph::at(d)] + g.groupSize[Graph::at(d)]; ++k)
            if (r->finished[k].load(std::memory_order_acquire) == 0 ||
                (g.spawns[Graph::at(k)] != 0 && r->childRan[k].load(std::memory_order_acquire) != 1))
                r->orderViolations->fetch_add(1);
    }
    if (g.throws[Graph::at(j)] != 0) throw std::runtime_error("injected failure");
    if (g.spawns[Graph::at(j)] != 0)
        jc.pool().submit({.entry = [r, j] { r->childRan[j].fetch_add(1, std::memory_order_release); }},
                         {.signal = &(*r->counters)[Graph::at(g.group[Graph::at(j)])]});
    r->finished[j].store(1, std::memory_order_release);
}

class StressTest : public ::testing::TestWithParam<StressParam> {};

TEST_P(StressTest, RandomGraphFromManyProducers) {
    constexpr int kJobs = 3000, kRounds = 10;
    SpuPool pool({.spus = GetParam().spus, .strategy = GetParam().strategy, .spinNs = GetParam().spinNs});
    uint64_t totalRun = 0, totalFailed = 0, totalSkipped = 0;
    for (int round = 0; round < kRounds; ++round) {
        const uint64_t seed = baseSeed() + static_cast<uint64_t>(round) * 7919 + static_cast<uint64_t>(GetParam().spus);
        SCOPED_TRACE("seed " + std::to_string(seed));
        const Graph graph(kJobs, seed);
        std::vector<DependencyCounter> counters(Graph::at(graph.groups()));
        auto ran = std::make_unique<std::atomic<int>[]>(kJobs);
        auto finished = std::make_unique<std::atomic<char>[]>(kJobs);
        auto childRan = std::make_unique<std::atomic<int>[]>(kJobs);
        std::atomic<int> orderViolations{0};
        const Round r{&graph, &counters, ran.get(), finished.get(), childRan.get(), &orderViolations};

        // Each group is held open until all of its jobs are submitted, whichever producers they
        // come from: one unit per job, signalled right after that job's submit().
        for (int g = 0; g < graph.groups(); ++g) counters[Graph::at(g)].add(static_cast<uint32_t>(graph.groupSize[Graph::at(g)]));

        std::vector<std::thread> producers;
        for (int p = 0; p < Graph::kProducers; ++p) {
            producers.emplace_back([&pool, &r, p] {
                const Graph& g = *r.graph;
                for (int j = p; j < g.jobs; j += Graph::kProducers) {
                    DependencyCounter& mine = (*r.counters)[Graph::at(g.group[Graph::at(j)])];
                    const int dep = g.dependsOn[Graph::at(j)];
                    pool.submit({.entry = [rp = &r, j](JobContext& jc) { runJob(rp, j, jc); },
                                 .priority = static_cast<Priority>(j % kPriorityLevels)},
                                {.signal = &mine, .waitFor = dep >= 0 ? &(*r.counters)[Graph::at(dep)] : nullptr});
                    mine.signal();
                }
            });
        }
        for (std::thread& t : producers) t.join();

        // The model: which jobs must have been skipped, and which groups failed.
        std::vector<char> groupFailed(Graph::at(graph.groups()), 0);
        int expectRun = 0, expectChildren = 0, expectFailed = 0, expectSkipped = 0;
        for (int j = 0; j < kJobs; ++j) {
            const int d = graph.dependsOn[Graph::at(j)];
            const bool skipped = d >= 0 && groupFailed[Graph::at(d)] != 0;
            const bool failed = !skipped && graph.throws[Graph::at(j)] != 0;
            if (skipped || failed) groupFailed[Graph::at(graph.group[Graph::at(j)])] = 1;
            expectRun += skipped ? 0 : 1;
            expectChildren += !skipped && graph.spawns[Graph::at(j)] != 0 ? 1 : 0;
            expectFailed += failed ? 1 : 0;
            expectSkipped += skipped ? 1 : 0;
            // Wait as we go: by the time the model reaches a group, its counter must finish.
            if (j + 1 == kJobs || graph.group[Graph::at(j + 1)] != graph.group[Graph::at(j)]) {
                const int g = graph.group[Graph::at(j)];
                const std::exception_ptr e = counters[Graph::at(g)].waitNoThrow();
                EXPECT_EQ(e != nullptr, groupFailed[Graph::at(g)] != 0) << "group " << g;
                if (e) {
                    EXPECT_THROW(std::rethrow_exception(e), std::runtime_error);
                }
            }
        }
        int runs = 0, children = 0;
        for (int j = 0; j < kJobs; ++j) {
            const int d = graph.dependsOn[Graph::at(j)];
            const bool skipped = d >= 0 && groupFailed[Graph::at(d)] != 0;
            EXPECT_EQ(ran[j].load(), skipped ? 0 : 1) << "job " << j;
            runs += ran[j].load();
            children += childRan[j].load();
        }
        EXPECT_EQ(runs, expectRun);
        EXPECT_EQ(children, expectChildren);
        EXPECT_EQ(orderViolations.load(), 0);
        EXPECT_GT(expectFailed, 0) << "the graph should exercise failures";
        EXPECT_GT(expectSkipped, 0) << "the graph should exercise skipped dependents";
        totalRun += static_cast<uint64_t>(expectRun + expectChildren);
        totalFailed += static_cast<uint64_t>(expectFailed);
        totalSkipped += static_cast<uint64_t>(expectSkipped);
        if (HasFailure()) break;
    }
    pool.shutdown();
    const SpuStats t = pool.stats().total();
    EXPECT_EQ(t.jobsRun, totalRun);
    EXPECT_EQ(t.jobsFailed, totalFailed);
    EXPECT_EQ(t.jobsSkipped, totalSkipped);
    EXPECT_FALSE(pool.takeUnobservedError());
}

// Many tiny fork/joins from three threads at once, with workers that sleep as soon as they are
// idle: every iteration races a submission against a worker emptying a queue and going to sleep.
TEST_P(StressTest, ForkJoinAgainstSleepingWorkers) {
    SpuPool pool({.spus = GetParam().spus, .strategy = GetParam().strategy, .spinNs = GetParam().spinNs});
    constexpr int kThreads = 3, kIterations = 3000;
    std::atomic<int> ran{0};
    std::atomic<int> expected{0};
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t)
        threads.emplace_back([&, t] {
            for (int i = 0; i < kIterations; ++i) {
                const int fan = 1 + (i + t) % 3;
                DependencyCounter c;
                for (int k = 0; k < fan; ++k) pool.submit({.entry = [&ran] { ran.fetch_add(1); }}, {.signal = &c});
                expected.fetch_add(fan);
                c.wait();
            }
        });
    for (std::thread& t : threads) t.join();
    EXPECT_EQ(ran.load(), expected.load());
}

INSTANTIATE_TEST_SUITE_P(
    Strategies, StressTest,
    ::testing::Values(StressParam{Strategy::kFifo, 6, 50'000}, StressParam{Strategy::kWorkStealing, 6, 50'000},
                      StressParam{Strategy::kPriority, 6, 50'000}, StressParam{Strategy::kWorkStealing, 3, 0},
                      StressParam{Strategy::kFifo, 2, 0}, StressParam{Strategy::kPriority, 1, 0}),
    [](const ::testing::TestParamInfo<StressParam>& p) {
        return std::string(strategyName(p.param.strategy)) + "_" + std::to_string(p.param.spus) + "spu" +
               (p.param.spinNs == 0 ? "_nospin" : "");
    });

}  // namespace
}  // namespace cf::jobs
