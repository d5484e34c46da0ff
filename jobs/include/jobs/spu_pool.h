// SpuPool: 1–6 worker threads that behave like SPURS-managed SPUs.
//
// Workers are named SPU0…SPU5 (pthread_setname_np, so gdb and top show them, and in the trace
// recorder) and each owns a 256 KB local-store arena for strict-mode jobs. Jobs are descriptors
// (job.h); dependencies are DependencyCounters (counter.h); ordered lists of jobs with sync points
// are JobChains (job_chain.h). docs/JOBS.md describes the model and how it maps to SPURS.
//
// Threads: submit() and submitList() may be called from any thread, including from inside a
// running job (a job's children go to its own SPU's queue under work stealing). shutdown() and
// the destructor are for the owning thread only, and not from inside a job. stats() may be called
// from any thread. A job that waits on a DependencyCounter runs other queued jobs on its SPU
// until the counter reaches zero (counter.h), so the submitter is one of the pool's threads and
// a fork/join inside a job costs no handoff.
//
// Idle SPUs spin briefly (PoolOptions::spinNs) looking for work, then sleep on a futex. submit()
// wakes a sleeper only when no SPU is spinning, so a burst of submissions costs at most one
// wake-up, and SPUs that are busy cost none. On a machine with fewer cores than SPUs, at most
// one SPU per core but one is woken while submissions keep coming from outside (a core stays
// free for the submitter; work submitted by a job may wake one SPU per core); one sleeping SPU
// watches the awake ones every 0.5 ms and joins in when they stall with work queued, or when
// submissions have stopped and a core is free. docs/JOBS.md has the details.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string_view>
#include <thread>
#include <vector>

#include "jobs/counter.h"
#include "jobs/job.h"

namespace cf {
class TraceRecorder;
}

namespace cf::jobs {

namespace detail {
struct JobRecord;
struct SpuState;
struct SpuFrame;
class RecordPool;
class Scheduler;
}  // namespace detail

inline constexpr int kMaxSpus = 6;      // SPUs available to a PS3 game
inline constexpr int kDefaultSpus = 6;
inline constexpr size_t kMaxListJobs = (1u << 24) - 1;  // jobs in one submitList(): what a counter counts

// Scheduling strategies, chosen when the pool is built (docs/JOBS.md compares them).
enum class Strategy : uint8_t {
    // One queue shared by every SPU, strictly first-in first-out. Fair and predictable; every
    // SPU contends for the same queue head, so throughput stops scaling first.
    kFifo,
    // A queue per SPU plus an inbox for submissions from outside the pool. Jobs submitted or
    // released by a job stay on its SPU; an SPU takes from its own queue, then a batch from the
    // inbox, then steals a batch from another SPU. Lowest contention and best locality; no global
    // order.
    kWorkStealing,
    // One FIFO queue per Priority level; an SPU always takes the highest non-empty level. Keeps
    // the critical path first; lower levels can starve under sustained load.
    kPriority,
};

// "fifo", "stealing", "priority".
std::string_view strategyName(Strategy s);
std::optional<Strategy> parseStrategy(std::string_view name);

// What shutdown() does with work that has not started.
enum class ShutdownMode : uint8_t {
    // Run everything already submitted, and everything it submits or releases, then stop.
    kDrain,
    // Do not start queued jobs: each completes with a JobCancelled error on its counter (jobs
    // released later by their dependencies likewise). Jobs already running finish.
    kCancel,
};

// Test and tooling hooks. Called on the thread named; keep them short.
struct PoolHooks {
    std::function<void()> onShutdownStarted{};  // in shutdown(), once new submissions are refused
};

struct PoolOptions {
    int spus = kDefaultSpus;                   // 1..kMaxSpus
    Strategy strategy = Strategy::kWorkStealing;
    ExecMode defaultMode = ExecMode::kStrict;  // for jobs whose mode is kPoolDefault
    TraceRecorder* trace = nullptr;            // per-job events when set and enabled
    uint32_t spinNs = 50'000;                  // how long an idle SPU looks for work before sleeping
    PoolHooks hooks{};
};

// Dependencies of one submission.
struct Deps {
    DependencyCounter* signal = nullptr;   // add(1) now, signal() when the job ends
    DependencyCounter* waitFor = nullptr;  // the job starts only after this reaches zero
};

// Counters of one SPU. Each is written only by its SPU.
struct SpuStats {
    uint64_t jobsRun = 0;       // started: DMA checks ran or the entry point was called
    uint64_t jobsFailed = 0;    // of those, threw or broke a DMA rule
    uint64_t jobsSkipped = 0;   // not run: cancelled, or a dependency failed
    uint64_t dmaGetBytes = 0;   // main memory -> local store: strict input lists, and dmaGet()
    uint64_t dmaPutBytes = 0;   // local store -> main memory: strict output lists, and dmaPut()
    uint64_t dmaTransfers = 0;  // list elements and explicit transfers
    uint64_t steals = 0;        // work stealing: jobs taken from another SPU's queue
    uint64_t sleeps = 0;        // times the SPU went to sleep
    SpuStats& operator+=(const SpuStats& o);
};

struct PoolStats {
    std::vector<SpuStats> spu;  // one per SPU
    uint64_t wakeups = 0;       // futex wake-ups of sleeping SPUs
    SpuStats total() const;
};

class SpuPool {
public:
    explicit SpuPool(PoolOptions options = {});
    // shutdown(ShutdownMode::kDrain) unless shutdown() was called.
    ~SpuPool();
    SpuPool(const SpuPool&) = delete;
    SpuPool& operator=(const SpuPool&) = delete;

    // Queues `job` (CHECKs it has an entry point). Any thread; from outside the pool only until
    // shutdown() begins, from inside a job at any time.
    void submit(JobDesc job, Deps deps = {});
    // Queues copies of `jobs` as one job list, as a SPURS job chain hands its SPUs a list of
    // descriptors: every job gets `deps` (`deps.signal` counts jobs.size() units, added at once;
    // every job waits for `deps.waitFor`), and the whole list is published with one atomic
    // exchange and at most one wake-up, where submit() costs one of each per job. The jobs are
    // queued in list order. CHECKs that each has an entry point. Same threads as submit().
    void submitList(std::span<const JobDesc> jobs, Deps deps = {});

    // Stops the pool: refuses new submissions from outside, handles queued work per `mode`, waits
    // for every job submitted so far — including jobs still waiting on a counter, so whoever holds
    // such a counter must signal it — and joins the workers. Idempotent.
    void shutdown(ShutdownMode mode = ShutdownMode::kDrain);

    int spuCount() const { return m_spuCount; }
    Strategy strategy() const { return m_strategy; }
    ExecMode defaultMode() const { return m_defaultMode; }
    PoolStats stats() const;
    // The first error of a job that had no signal counter to report it to (null when none);
    // clears it.
    std::exception_ptr takeUnobservedError();

    // The SPU index of the calling thread when it is a worker of any pool, else -1.
    static int currentSpu();

private:
    friend class DependencyCounter;

    // DependencyCounter::wait() on an SPU thread: runs the SPU's queued work (and steals) until
    // `c` is done, then returns its error.
    static std::exception_ptr helpUntilDone(DependencyCounter& c);

    void workerMain(int spu);
    detail::JobRecord* findWork(int spu);
    detail::JobRecord* spinForWork(int spu);
    void sleepUntilWork(int spu, bool asWatch);
    bool quiescent() const;
    uint64_t progress() const;  // jobs started or skipped so far, all SPUs
    void wakeAll();
    // Wakes one sleeping SPU unless one is already spinning or being woken.
    // `fromSpu` >= 0: the submitter is one of the SPUs, so no core needs to be left to it.
    void notifyWork(int fromSpu);
    // Fills a record from `job` (copied or moved, per `Desc`) for submission by `spu`.
    template <typename Desc>
    detail::JobRecord* makeRecord(Desc&& job, DependencyCounter* signal, int spu);
    // Queues first..last (linked through `next`, `count` jobs) with one publication, or parks
    // them on `waitFor`.
    void publish(detail::JobRecord* first, detail::JobRecord* last, uint32_t count, DependencyCounter* waitFor,
                 int spu);
    void enqueue(detail::JobRecord* first, detail::JobRecord* last, int fromSpu);
    // Jobs first..last (`count`, linked through `next`, in release order) released by a counter
    // reaching zero; `upstream` is the counter's error, if any. One publication for all of them.
    void enqueueReleased(detail::JobRecord* first, detail::JobRecord* last, uint32_t count,
                         const std::exception_ptr& upstream);
    void execute(int spu, detail::JobRecord* job);
    void runStrict(detail::SpuFrame& frame, detail::JobRecord& job, JobContext& ctx);
    void finish(int spu, detail::JobRecord* job, std::exception_ptr error);
    void flushSignal(detail::SpuState& spu);
    void recordUnobserved(std::exception_ptr error);

    const int m_spuCount;
    const Strategy m_strategy;
    const ExecMode m_defaultMode;
    TraceRecorder* const m_trace;
    const uint32_t m_spinNs;
    const int m_awakeWhileFed;  // SPUs woken (and spinning) at most: a core is left to the submitter
    const int m_awakeMax;       // SPUs the watch brings in once submissions stop: one per core
    PoolHooks m_hooks;

    std::unique_ptr<detail::Scheduler> m_scheduler;
    std::unique_ptr<detail::RecordPool> m_records;
    std::vector<std::unique_ptr<detail::SpuState>> m_spus;

    // Idle-worker bookkeeping, read by every submit(): kept together on one line.
    struct alignas(64) Idle {
        std::atomic<int> spinning{0};      // workers looking for work
        std::atomic<int> sleepers{0};      // workers in (or entering) sleep
        std::atomic<bool> wakePending{false};
        std::atomic<bool> stopping{false};    // shutdown() began
        std::atomic<bool> cancelling{false};  // shutdown(kCancel)
        std::atomic<bool> watchArmed{false};  // a sleeping SPU watches the awake ones for stalls
        std::atomic<bool> wokenFromInside{false};  // the last wake-up was asked for by an SPU
    };
    Idle m_idle;
    alignas(64) std::atomic<uint32_t> m_epoch{0};  // sleepers wait on this (futex)
    alignas(64) std::atomic<int64_t> m_parked{0};  // jobs waiting on a counter
    std::atomic<uint64_t> m_wakeups{0};
    alignas(64) std::atomic<uint64_t> m_externalSubmits{0};  // submissions from outside the pool

    std::mutex m_shutdownMutex;
    bool m_joined = false;
    std::mutex m_unobservedMutex;
    std::exception_ptr m_unobserved;
};

}  // namespace cf::jobs
