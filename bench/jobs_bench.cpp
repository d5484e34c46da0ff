#include "bench/jobs_bench.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <span>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "jobs/spu_pool.h"

namespace cf::bench {
namespace {

using Clock = std::chrono::steady_clock;
using jobs::DependencyCounter;
using jobs::ExecMode;
using jobs::JobContext;
using jobs::JobDesc;
using jobs::SpuPool;
using jobs::Strategy;

constexpr Strategy kStrategies[] = {Strategy::kFifo, Strategy::kWorkStealing, Strategy::kPriority};
constexpr int kFan = 64;
constexpr uint32_t kDmaBlock = 4096;
constexpr int kDmaInputs = 4;
constexpr int kDmaInputSets = 64;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Lets spinning workers of the side that just ran go to sleep before the other side starts.
void settle() { std::this_thread::sleep_for(std::chrono::milliseconds(5)); }

struct Sizes {
    uint64_t emptyJobs, forkjoinIterations, parallelJobs, dmaJobs;
    int repetitions;
};

Sizes sizesFor(const JobsBenchOptions& o) {
    Sizes s = o.quick ? Sizes{10'000, 100, 400, 512, 3} : Sizes{200'000, 1'000, 4'000, 4'096, 5};
    if (o.repetitions > 0) s.repetitions = o.repetitions;
    return s;
}

// The parallel-for's per-job cost: a dependent chain of multiply-adds the compiler cannot fold.
uint64_t busyWork(uint64_t iterations, uint64_t seed) {
    uint64_t x = seed | 1;
    for (uint64_t i = 0; i < iterations; ++i) x = x * 6364136223846793005ull + 1442695040888963407ull;
    return x;
}

// Iterations of busyWork that take `us` microseconds on this machine (best of several runs).
uint64_t calibrate(double us) {
    constexpr uint64_t kProbe = 1u << 20;
    double best = 1e9;
    volatile uint64_t sink = 0;
    for (int i = 0; i < 7; ++i) {
        const auto t0 = Clock::now();
        sink = sink + busyWork(kProbe, static_cast<uint64_t>(i));
        best = std::min(best, secondsSince(t0));
    }
    return std::max<uint64_t>(1, static_cast<uint64_t>(us * 1e-6 / (best / kProbe)));
}

// One busy thread per hardware thread against one alone, each doing ~20 ms of work.
double parallelSpeedup(int threads) {
    const uint64_t iterations = calibrate(20'000.0);
    std::vector<double> one, all;
    for (int rep = 0; rep < 3; ++rep) {
        auto t0 = Clock::now();
        volatile uint64_t sink = busyWork(iterations, 1);
        (void)sink;
        one.push_back(secondsSince(t0));
        std::vector<std::thread> pool;
        t0 = Clock::now();
        for (int t = 0; t < threads; ++t)
            pool.emplace_back([iterations, t] {
                volatile uint64_t s2 = busyWork(iterations, static_cast<uint64_t>(t) + 2);
                (void)s2;
            });
        for (std::thread& t : pool) t.join();
        all.push_back(secondsSince(t0));
    }
    const double a = median(std::move(all));
    return a > 0 ? threads * median(std::move(one)) / a : 0;
}

// oneTBB with exactly `threads` threads: an arena of that concurrency, and a global limit so the
// market grants it that many even on a smaller machine.
class TbbSide {
public:
    explicit TbbSide(int threads)
        : m_limit(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(threads)), m_arena(threads) {}
    template <typename F>
    void run(F&& f) {
        m_arena.execute(std::forward<F>(f));
    }

private:
    tbb::global_control m_limit;
    tbb::task_arena m_arena;
};

// --- the workloads, each returning seconds for one repetition ----------------------------------

double oursEmpty(SpuPool& pool, uint64_t n) {
    DependencyCounter done;
    const auto t0 = Clock::now();
    for (uint64_t i = 0; i < n; ++i) pool.submit({.entry = [] {}}, {.signal = &done});
    done.wait();
    return secondsSince(t0);
}

// How the pool's side of `empty` and `forkjoin64` submits.
enum class Submitter {
    kPpu,       // the calling (PPU) thread, one submit() per job, then DependencyCounter::wait()
    kSpu,       // a job on the pool, one submit() per job; its wait() runs jobs meanwhile
    kSpuLists,  // a job on the pool, job lists of kFan jobs (submitList), then wait()
};

// kFan empty descriptors: the job list the kSpuLists submitter hands over.
std::span<const JobDesc> emptyList(uint64_t n) {
    static const std::vector<JobDesc> kList(kFan, JobDesc{.entry = [] {}, .mode = ExecMode::kDirect});
    return std::span<const JobDesc>(kList).first(static_cast<size_t>(std::min<uint64_t>(n, kFan)));
}

// Submits `n` empty jobs signalling `done` from the calling thread, one by one or as lists.
void submitEmpty(SpuPool& pool, uint64_t n, bool lists, DependencyCounter& done) {
    if (lists)
        for (uint64_t i = 0; i < n; i += kFan) pool.submitList(emptyList(n - i), {.signal = &done});
    else
        for (uint64_t i = 0; i < n; ++i) pool.submit({.entry = [] {}}, {.signal = &done});
}

// Runs `body` as a job on the pool (so its submitter is one of the pool's threads, as oneTBB's
// is one of its arena's) and waits for it from the calling thread.
template <typename F>
void onPool(SpuPool& pool, F& body) {
    DependencyCounter root;
    pool.submit({.entry = [b = &body] { (*b)(); }, .mode = ExecMode::kDirect}, {.signal = &root});
    root.wait();
}

double oursEmptyFrom(SpuPool& pool, uint64_t n, Submitter who) {
    if (who == Submitter::kPpu) return oursEmpty(pool, n);
    double s = 0;
    auto body = [&] {
        DependencyCounter done;
        const auto t0 = Clock::now();
        submitEmpty(pool, n, who == Submitter::kSpuLists, done);
        done.wait();
        s = secondsSince(t0);
    };
    onPool(pool, body);
    return s;
}

double tbbEmpty(TbbSide& tbb, uint64_t n) {
    double s = 0;
    tbb.run([&] {
        tbb::task_group tg;
        const auto t0 = Clock::now();
        for (uint64_t i = 0; i < n; ++i) tg.run([] {});
        tg.wait();
        s = secondsSince(t0);
    });
    return s;
}

// Median fork/join latency of one repetition, in seconds.
double oursForkJoin(SpuPool& pool, uint64_t iterations) {
    std::vector<double> lat;
    lat.reserve(iterations);
    DependencyCounter done;
    for (uint64_t it = 0; it < iterations; ++it) {
        const auto t0 = Clock::now();
        for (int i = 0; i < kFan; ++i) pool.submit({.entry = [] {}}, {.signal = &done});
        done.wait();
        lat.push_back(secondsSince(t0));
    }
    return median(std::move(lat));
}

double oursForkJoinFrom(SpuPool& pool, uint64_t iterations, Submitter who) {
    if (who == Submitter::kPpu) return oursForkJoin(pool, iterations);
    std::vector<double> lat;
    lat.reserve(iterations);
    auto body = [&] {
        DependencyCounter done;
        for (uint64_t it = 0; it < iterations; ++it) {
            const auto t0 = Clock::now();
            submitEmpty(pool, kFan, who == Submitter::kSpuLists, done);
            done.wait();
            lat.push_back(secondsSince(t0));
        }
    };
    onPool(pool, body);
    return median(std::move(lat));
}

double tbbForkJoin(TbbSide& tbb, uint64_t iterations) {
    std::vector<double> lat;
    lat.reserve(iterations);
    tbb.run([&] {
        tbb::task_group tg;
        for (uint64_t it = 0; it < iterations; ++it) {
            const auto t0 = Clock::now();
            for (int i = 0; i < kFan; ++i) tg.run([] {});
            tg.wait();
            lat.push_back(secondsSince(t0));
        }
    });
    return median(std::move(lat));
}

double oursParallel(SpuPool& pool, uint64_t n, uint64_t iterations, std::vector<uint64_t>& sink) {
    DependencyCounter done;
    uint64_t* out = sink.data();
    const auto t0 = Clock::now();
    for (uint64_t i = 0; i < n; ++i)
        pool.submit({.entry = [out, i, iterations] { out[i] = busyWork(iterations, i); }, .mode = ExecMode::kDirect},
                    {.signal = &done});
    done.wait();
    return secondsSince(t0);
}

double tbbParallel(TbbSide& tbb, uint64_t n, uint64_t iterations, std::vector<uint64_t>& sink) {
    double s = 0;
    uint64_t* out = sink.data();
    tbb.run([&] {
        tbb::task_group tg;
        const auto t0 = Clock::now();
        for (uint64_t i = 0; i < n; ++i) tg.run([out, i, iterations] { out[i] = busyWork(iterations, i); });
        tg.wait();
        s = secondsSince(t0);
    });
    return s;
}

// The DMA workload's memory: shared read-only inputs, one output block per job.
struct DmaData {
    struct alignas(128) Block {
        std::byte bytes[kDmaBlock];
    };
    std::vector<Block> inputs;   // kDmaInputSets * kDmaInputs
    std::vector<Block> outputs;  // one per job
    explicit DmaData(uint64_t jobs) : inputs(kDmaInputSets * kDmaInputs), outputs(jobs) {
        for (size_t b = 0; b < inputs.size(); ++b)
            for (uint32_t i = 0; i < kDmaBlock; ++i) inputs[b].bytes[i] = static_cast<std::byte>((b * 31 + i) & 0xFF);
    }
    const Block* input(uint64_t job, int k) const { return &inputs[(job % kDmaInputSets) * kDmaInputs + static_cast<size_t>(k)]; }
};

// The job body, identical in both modes and for TBB: XOR of the inputs, 64 bits at a time.
void xorBlocks(const uint64_t* const in[kDmaInputs], uint64_t* out) {
    for (uint32_t w = 0; w < kDmaBlock / 8; ++w) out[w] = in[0][w] ^ in[1][w] ^ in[2][w] ^ in[3][w];
}

std::vector<JobDesc> dmaJobs(DmaData& data, uint64_t n, ExecMode mode) {
    std::vector<JobDesc> v;
    v.reserve(n);
    for (uint64_t j = 0; j < n; ++j) {
        JobDesc d{.entry =
                      [](JobContext& ctx) {
                          const uint64_t* in[kDmaInputs];
                          for (int k = 0; k < kDmaInputs; ++k) in[k] = ctx.inputAs<uint64_t>(static_cast<size_t>(k)).data();
                          xorBlocks(in, ctx.outputAs<uint64_t>(0).data());
                      },
                  .mode = mode};
        for (int k = 0; k < kDmaInputs; ++k) d.inputs.push_back({data.input(j, k), kDmaBlock});
        d.outputs.push_back({&data.outputs[j], kDmaBlock});
        v.push_back(std::move(d));
    }
    return v;
}

double oursDma(SpuPool& pool, DmaData& data, uint64_t n, ExecMode mode) {
    std::vector<JobDesc> descs = dmaJobs(data, n, mode);  // built outside the timed region
    DependencyCounter done;
    const auto t0 = Clock::now();
    for (JobDesc& d : descs) pool.submit(std::move(d), {.signal = &done});
    done.wait();
    return secondsSince(t0);
}

double tbbDma(TbbSide& tbb, DmaData& data, uint64_t n) {
    double s = 0;
    tbb.run([&] {
        tbb::task_group tg;
        const auto t0 = Clock::now();
        for (uint64_t j = 0; j < n; ++j)
            tg.run([&data, j] {
                const uint64_t* in[kDmaInputs];
                for (int k = 0; k < kDmaInputs; ++k) in[k] = reinterpret_cast<const uint64_t*>(data.input(j, k)->bytes);
                xorBlocks(in, reinterpret_cast<uint64_t*>(data.outputs[j].bytes));
            });
        tg.wait();
        s = secondsSince(t0);
    });
    return s;
}

// Runs `ours` and then `tbb` repetitions + 1 warm-up each; returns their median seconds.
template <typename Ours, typename Tbb>
std::pair<double, double> sideBySide(int repetitions, Ours&& ours, Tbb&& tbb) {
    std::vector<double> a, b;
    ours();
    for (int r = 0; r < repetitions; ++r) a.push_back(ours());
    settle();
    tbb();
    for (int r = 0; r < repetitions; ++r) b.push_back(tbb());
    settle();
    return {median(std::move(a)), median(std::move(b))};
}

// The median of `repetitions` runs of `f` after an untimed warm-up (the pool's other submitters,
// measured after the side-by-side pair).
template <typename F>
double medianOf(int repetitions, F&& f) {
    std::vector<double> v;
    f();
    for (int r = 0; r < repetitions; ++r) v.push_back(f());
    settle();
    return median(std::move(v));
}

bool wanted(const JobsBenchOptions& o, const std::string& name) {
    return o.cases.empty() || std::find(o.cases.begin(), o.cases.end(), name) != o.cases.end();
}

std::string rate(double perS) {
    char buf[32];
    if (perS >= 1e6)
        std::snprintf(buf, sizeof buf, "%.2fM", perS / 1e6);
    else if (perS >= 1e3)
        std::snprintf(buf, sizeof buf, "%.1fk", perS / 1e3);
    else
        std::snprintf(buf, sizeof buf, "%.0f", perS);
    return buf;
}

}  // namespace

const std::vector<std::string>& jobsBenchCaseNames() {
    static const std::vector<std::string> kNames = {"empty", "forkjoin64", "parallel_for", "dma_strict", "dma_direct"};
    return kNames;
}

JobsBenchReport runJobsBench(const JobsBenchOptions& options) {
    const Sizes sz = sizesFor(options);
    JobsBenchReport report;
    report.host.hardwareThreads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    report.host.speedupBefore = parallelSpeedup(report.host.hardwareThreads);
    std::vector<JobsBenchResult>& out = report.results;

    auto result = [&](const std::string& name, int spus, Strategy s, ExecMode mode, uint64_t jobs) -> JobsBenchResult& {
        JobsBenchResult r;
        r.name = name;
        r.spus = spus;
        r.strategy = std::string(jobs::strategyName(s));
        r.mode = mode == ExecMode::kStrict ? "strict" : "direct";
        r.jobs = jobs;
        r.repetitions = sz.repetitions;
        out.push_back(r);
        return out.back();
    };
    auto finishRate = [](JobsBenchResult& r, double ours, double tbb) {
        r.jobsPerS = ours > 0 ? static_cast<double>(r.jobs) / ours : 0;
        r.tbbJobsPerS = tbb > 0 ? static_cast<double>(r.jobs) / tbb : 0;
        r.ratio = r.tbbJobsPerS > 0 ? r.jobsPerS / r.tbbJobsPerS : 0;
    };

    if (wanted(options, "empty"))
        for (int spus : options.spus)
            for (Strategy s : kStrategies) {
                SpuPool pool({.spus = spus, .strategy = s});
                TbbSide tbb(spus);
                const auto [ours, theirs] =
                    sideBySide(sz.repetitions, [&] { return oursEmptyFrom(pool, sz.emptyJobs, Submitter::kSpuLists); },
                               [&] { return tbbEmpty(tbb, sz.emptyJobs); });
                JobsBenchResult& r = result("empty", spus, s, ExecMode::kDirect, sz.emptyJobs);
                finishRate(r, ours, theirs);
                const double n = static_cast<double>(sz.emptyJobs);
                r.spuJobsPerS = n / medianOf(sz.repetitions, [&] { return oursEmptyFrom(pool, sz.emptyJobs, Submitter::kSpu); });
                r.ppuJobsPerS = n / medianOf(sz.repetitions, [&] { return oursEmptyFrom(pool, sz.emptyJobs, Submitter::kPpu); });
            }

    if (wanted(options, "forkjoin64"))
        for (int spus : options.spus)
            for (Strategy s : kStrategies) {
                SpuPool pool({.spus = spus, .strategy = s});
                TbbSide tbb(spus);
                const auto [ours, theirs] =
                    sideBySide(sz.repetitions,
                               [&] { return oursForkJoinFrom(pool, sz.forkjoinIterations, Submitter::kSpuLists); },
                               [&] { return tbbForkJoin(tbb, sz.forkjoinIterations); });
                JobsBenchResult& r = result("forkjoin64", spus, s, ExecMode::kDirect, kFan);
                finishRate(r, ours, theirs);
                r.latencyUs = ours * 1e6;
                const double spuS = medianOf(sz.repetitions, [&] { return oursForkJoinFrom(pool, sz.forkjoinIterations, Submitter::kSpu); });
                const double ppuS = medianOf(sz.repetitions, [&] { return oursForkJoinFrom(pool, sz.forkjoinIterations, Submitter::kPpu); });
                r.spuLatencyUs = spuS * 1e6;
                r.ppuLatencyUs = ppuS * 1e6;
                r.spuJobsPerS = kFan / spuS;
                r.ppuJobsPerS = kFan / ppuS;
                r.tbbLatencyUs = theirs * 1e6;
            }

    if (wanted(options, "parallel_for")) {
        const uint64_t iterations = calibrate(5.0);
        std::vector<uint64_t> sink(sz.parallelJobs);
        for (int spus : options.spus)
            for (Strategy s : kStrategies) {
                SpuPool pool({.spus = spus, .strategy = s});
                TbbSide tbb(spus);
                const auto [ours, theirs] =
                    sideBySide(sz.repetitions, [&] { return oursParallel(pool, sz.parallelJobs, iterations, sink); },
                               [&] { return tbbParallel(tbb, sz.parallelJobs, iterations, sink); });
                finishRate(result("parallel_for", spus, s, ExecMode::kDirect, sz.parallelJobs), ours, theirs);
            }
    }

    const bool strict = wanted(options, "dma_strict"), direct = wanted(options, "dma_direct");
    if (strict || direct) {
        DmaData data(sz.dmaJobs);
        constexpr uint64_t kBytes = kDmaInputs * kDmaBlock + kDmaBlock;
        for (int spus : options.spus) {
            SpuPool pool({.spus = spus, .strategy = Strategy::kWorkStealing});
            TbbSide tbb(spus);
            double strictS = 0, directS = 0, tbbS = 0;
            if (strict) {
                std::tie(strictS, tbbS) =
                    sideBySide(sz.repetitions, [&] { return oursDma(pool, data, sz.dmaJobs, ExecMode::kStrict); },
                               [&] { return tbbDma(tbb, data, sz.dmaJobs); });
            }
            // Direct is always measured when strict is, for the overhead figure.
            double tbbS2 = 0;
            std::tie(directS, tbbS2) =
                sideBySide(sz.repetitions, [&] { return oursDma(pool, data, sz.dmaJobs, ExecMode::kDirect); },
                           [&] { return tbbDma(tbb, data, sz.dmaJobs); });
            if (strict) {
                JobsBenchResult& r = result("dma_strict", spus, Strategy::kWorkStealing, ExecMode::kStrict, sz.dmaJobs);
                finishRate(r, strictS, tbbS);
                r.dmaBytesPerJob = kBytes;
                r.overheadPct = directS > 0 ? (strictS / directS - 1.0) * 100.0 : 0;
            }
            if (direct) {
                JobsBenchResult& r = result("dma_direct", spus, Strategy::kWorkStealing, ExecMode::kDirect, sz.dmaJobs);
                finishRate(r, directS, tbbS2);
            }
        }
    }
    report.host.speedupAfter = parallelSpeedup(report.host.hardwareThreads);
    return report;
}

std::string formatJobsJsonLines(const JobsBenchReport& report) {
    std::string s;
    const double host = std::min(report.host.speedupBefore, report.host.speedupAfter);
    for (const JobsBenchResult& r : report.results) {
        nlohmann::json j = {{"name", r.name},
                            {"spus", r.spus},
                            {"strategy", r.strategy},
                            {"mode", r.mode},
                            {"jobs", r.jobs},
                            {"reps", r.repetitions},
                            {"jobs_per_s", r.jobsPerS},
                            {"tbb_jobs_per_s", r.tbbJobsPerS},
                            {"ratio", r.ratio},
                            {"host_speedup", host}};
        if (r.name == "empty" || r.name == "forkjoin64") {
            j["submitter"] = "spu_lists";
            j["spu_jobs_per_s"] = r.spuJobsPerS;
            j["ppu_jobs_per_s"] = r.ppuJobsPerS;
        }
        if (r.name == "forkjoin64") {
            j["latency_us"] = r.latencyUs;
            j["tbb_latency_us"] = r.tbbLatencyUs;
            j["spu_latency_us"] = r.spuLatencyUs;
            j["ppu_latency_us"] = r.ppuLatencyUs;
        }
        if (r.name == "dma_strict") {
            j["dma_bytes_per_job"] = r.dmaBytesPerJob;
            j["overhead_pct"] = r.overheadPct;
        }
        s += j.dump() + "\n";
    }
    return s;
}

std::string formatJobsTable(const JobsBenchReport& report) {
    std::ostringstream o;
    char line[320];
    std::snprintf(line, sizeof line, "host: %d hardware threads; %d busy threads ran %.2fx as fast as one before the run, "
                  "%.2fx after\n", report.host.hardwareThreads, report.host.hardwareThreads, report.host.speedupBefore,
                  report.host.speedupAfter);
    o << line;
    std::snprintf(line, sizeof line, "%-13s %4s %-9s %-6s %10s %10s %6s  %s\n", "case", "spus", "strategy", "mode",
                  "jobs/s", "tbb jobs/s", "ratio", "notes");
    o << line;
    for (const JobsBenchResult& r : report.results) {
        std::string notes;
        char buf[160];
        if (r.name == "forkjoin64") {
            std::snprintf(buf, sizeof buf, "%.2f us per fork/join (tbb %.2f us; one by one %.2f, from the PPU %.2f)",
                          r.latencyUs, r.tbbLatencyUs, r.spuLatencyUs, r.ppuLatencyUs);
            notes = buf;
        } else if (r.name == "empty") {
            std::snprintf(buf, sizeof buf, "one by one %s/s, from the PPU %s/s", rate(r.spuJobsPerS).c_str(),
                          rate(r.ppuJobsPerS).c_str());
            notes = buf;
        } else if (r.name == "dma_strict") {
            std::snprintf(buf, sizeof buf, "%+.0f%% time vs direct, %llu B DMA per job", r.overheadPct,
                          static_cast<unsigned long long>(r.dmaBytesPerJob));
            notes = buf;
        }
        std::snprintf(line, sizeof line, "%-13s %4d %-9s %-6s %10s %10s %6.2f  %s\n", r.name.c_str(), r.spus,
                      r.strategy.c_str(), r.mode.c_str(), rate(r.jobsPerS).c_str(), rate(r.tbbJobsPerS).c_str(), r.ratio,
                      notes.c_str());
        o << line;
    }
    return o.str();
}

std::string formatJobsCsv(const JobsBenchReport& report) {
    std::ostringstream o;
    const double host = std::min(report.host.speedupBefore, report.host.speedupAfter);
    o << "name,spus,strategy,mode,jobs,reps,jobs_per_s,tbb_jobs_per_s,ratio,latency_us,tbb_latency_us,dma_bytes_per_job,"
         "overhead_pct,host_speedup,spu_jobs_per_s,ppu_jobs_per_s,spu_latency_us,ppu_latency_us\n";
    for (const JobsBenchResult& r : report.results)
        o << r.name << ',' << r.spus << ',' << r.strategy << ',' << r.mode << ',' << r.jobs << ',' << r.repetitions << ','
          << r.jobsPerS << ',' << r.tbbJobsPerS << ',' << r.ratio << ',' << r.latencyUs << ',' << r.tbbLatencyUs << ','
          << r.dmaBytesPerJob << ',' << r.overheadPct << ',' << host << ',' << r.spuJobsPerS << ',' << r.ppuJobsPerS
          << ',' << r.spuLatencyUs << ',' << r.ppuLatencyUs << '\n';
    return o.str();
}

cf::Status runJobsBenchCommand(const JobsBenchCommand& command, std::ostream& out) {
    const JobsBenchOptions& o = command.options;
    for (int s : o.spus)
        if (s < 1 || s > jobs::kMaxSpus)
            return cf::Error{"bad SPU count", "--spus", std::to_string(s) + " is outside 1..6", cf::ExitCode::kUsage};
    if (o.spus.empty()) return cf::Error{"bad SPU count", "--spus", "no SPU count given", cf::ExitCode::kUsage};
    for (const std::string& c : o.cases) {
        const auto& names = jobsBenchCaseNames();
        if (std::find(names.begin(), names.end(), c) == names.end())
            return cf::Error{"unknown case", "--case", "'" + c + "' (cases: empty, forkjoin64, parallel_for, dma_strict, dma_direct)",
                             cf::ExitCode::kUsage};
    }
    if (o.repetitions < 0)
        return cf::Error{"bad repetition count", "--reps", "must be at least 1", cf::ExitCode::kUsage};

    // Open the CSV first: a bad path should not cost a whole run.
    std::ofstream csv;
    if (!command.csvPath.empty()) {
        csv.open(command.csvPath, std::ios::binary | std::ios::trunc);
        if (!csv) return cf::Error{"cannot write CSV", command.csvPath, std::strerror(errno)};
    }
    const JobsBenchReport report = runJobsBench(o);
    out << (command.json ? formatJobsJsonLines(report) : formatJobsTable(report));
    if (csv.is_open()) {
        csv << formatJobsCsv(report);
        if (!csv.flush()) return cf::Error{"cannot write CSV", command.csvPath, std::strerror(errno)};
    }
    return {};
}

}  // namespace cf::bench
