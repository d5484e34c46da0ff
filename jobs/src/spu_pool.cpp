#include "jobs/spu_pool.h"

#include <linux/futex.h>
#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <ctime>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "common/check.h"
#include "common/trace.h"
#include "job_record.h"
#include "local_store.h"
#include "scheduler.h"
#include "spin_lock.h"

namespace cf::jobs {
namespace detail {

// What a running job uses of its SPU. A job that waits on a counter runs other jobs on the same
// SPU meanwhile (SpuPool::helpUntilDone); each of those gets the frame of its nesting depth, so it
// cannot overwrite the waiting job's local store or DMA offsets.
struct SpuFrame {
    struct alignas(128) LocalStore {
        std::byte bytes[kLocalStoreBytes];
    };
    // Allocated by the first strict job at this depth, not cleared: a local store's contents are
    // unspecified when a job starts.
    std::unique_ptr<LocalStore> localStore;
    std::vector<std::byte> directScratch;
    std::vector<uint32_t> inputOffsets;
    std::vector<uint32_t> outputOffsets;
};

// Per-SPU state. Only the SPU itself writes it, except `stats`, which anyone may read.
struct alignas(64) SpuState {
    // Counters written by the SPU with plain load+store (it is their only writer).
    struct alignas(64) Counters {
        std::atomic<uint64_t> jobsRun{0}, jobsFailed{0}, jobsSkipped{0}, dmaGetBytes{0}, dmaPutBytes{0},
            dmaTransfers{0}, steals{0}, sleeps{0};
    };

    using Frame = SpuFrame;
    Frame& frame(uint32_t d) {
        while (frames.size() <= d) frames.push_back(std::make_unique<Frame>());
        return *frames[d];
    }

    std::thread thread;
    std::vector<std::unique_ptr<Frame>> frames;
    uint32_t depth = 0;  // jobs running on this SPU (more than one while a job waits)
    // Completions not yet published: `pendingCount` signals owed to `pendingSignal`.
    DependencyCounter* pendingSignal = nullptr;
    uint32_t pendingCount = 0;
    // Spinning next to another thread on one core (see spinForWork).
    uint64_t nextMoveNs = 0;
    cpu_set_t affinity{};  // the CPUs the thread may run on, as given when it started
    bool haveAffinity = false;
    Counters stats;
};
static_assert(alignof(SpuState) == 64 && sizeof(SpuState) % 64 == 0,
              "each SPU's state sits on its own cache lines");
static_assert(sizeof(SpuState::Counters) % 64 == 0, "SPU counters sit on their own cache lines");

static_assert(sizeof(std::atomic<uint32_t>) == sizeof(uint32_t) && std::atomic<uint32_t>::is_always_lock_free,
              "the futex word is a plain 32-bit integer");

bool futexWait(std::atomic<uint32_t>& word, uint32_t expected, uint64_t timeoutNs) {
    timespec ts{};
    if (timeoutNs != 0) {
        ts.tv_sec = static_cast<time_t>(timeoutNs / 1'000'000'000);
        ts.tv_nsec = static_cast<long>(timeoutNs % 1'000'000'000);
    }
    const long r = syscall(SYS_futex, reinterpret_cast<uint32_t*>(&word), FUTEX_WAIT_PRIVATE, expected,
                           timeoutNs != 0 ? &ts : nullptr, nullptr, 0);
    return !(r == -1 && errno == ETIMEDOUT);
}

void futexWake(std::atomic<uint32_t>& word, int count) {
    syscall(SYS_futex, reinterpret_cast<uint32_t*>(&word), FUTEX_WAKE_PRIVATE, count, nullptr, nullptr, 0);
}

namespace {

void bump(std::atomic<uint64_t>& counter, uint64_t n = 1) {
    counter.store(counter.load(std::memory_order_relaxed) + n, std::memory_order_relaxed);
}

}  // namespace

RecordPool::RecordPool(int spus) : m_local(static_cast<size_t>(spus)) {}

void RecordPool::refill(Stack& s) {
    {
        std::lock_guard lock(m_sharedMutex);
        if (!m_shared.empty()) {
            std::copy(m_shared.back().begin(), m_shared.back().end(), s.items);
            s.count = kBatch;
            m_shared.pop_back();
            return;
        }
    }
    auto slab = std::make_unique<JobRecord[]>(kBatch);
    for (uint32_t i = 0; i < kBatch; ++i) s.items[i] = &slab[kBatch - 1 - i];
    s.count = kBatch;
    std::lock_guard lock(m_sharedMutex);
    m_slabs.push_back(std::move(slab));
}

JobRecord* RecordPool::allocate(int spu) {
    if (spu >= 0) {
        Stack& s = m_local[static_cast<size_t>(spu)].stack;
        if (s.count == 0) refill(s);
        return s.pop();
    }
    SpinLockGuard guard(m_externalLock);
    if (m_external.count == 0) refill(m_external);
    return m_external.pop();
}

void RecordPool::release(int spu, JobRecord* r) {
    Stack& s = m_local[static_cast<size_t>(spu)].stack;
    if (s.count == 2 * kBatch) {
        // Give away the records freed longest ago; the recent ones are the likeliest in cache.
        Batch batch;
        std::copy(s.items, s.items + kBatch, batch.begin());
        std::copy(s.items + kBatch, s.items + 2 * kBatch, s.items);
        s.count = kBatch;
        std::lock_guard lock(m_sharedMutex);
        m_shared.push_back(batch);
    }
    s.items[s.count++] = r;
}

}  // namespace detail

namespace {

thread_local int t_spu = -1;
thread_local SpuPool* t_pool = nullptr;

// An SPU publishes at most this many completions of one counter at once.
constexpr uint32_t kSignalBatch = 256;

// Pauses between two looks at the queues while spinning (a pause is 10-40 ns). Looking more
// often than a producer pushes puts the consumer in lockstep with it, each job then costing a
// cache-line round trip; a little slack lets a backlog form that is drained in one go.
constexpr int kPollPauses = 16;
// Rounds of looking between two yields of a spinner (about 4 µs).
constexpr uint32_t kYieldRounds = 8;

// A spinner's yield that takes longer than this ran another thread on its core; the spinner
// then moves to another core, at most once per interval (see spinForWork).
constexpr uint64_t kSharedCoreNs = 3'000;
constexpr uint64_t kMoveIntervalNs = 1'000'000;

// Asks the kernel to run the calling thread on another of the CPUs it may use: excludes the
// current one from its affinity for a moment (the kernel migrates it at once), then restores it.
void moveOffThisCore(detail::SpuState& me) {
    if (!me.haveAffinity) return;
    const int cpu = sched_getcpu();
    if (cpu < 0 || !CPU_ISSET(cpu, &me.affinity) || CPU_COUNT(&me.affinity) < 2) return;
    cpu_set_t others = me.affinity;
    CPU_CLR(cpu, &others);
    if (pthread_setaffinity_np(pthread_self(), sizeof others, &others) == 0)
        pthread_setaffinity_np(pthread_self(), sizeof me.affinity, &me.affinity);
}

// Jobs nested on one SPU by waits inside jobs, at most: a deeper waiter takes no work and spins
// until other SPUs finish what it waits for. Under work stealing nesting follows the jobs' own
// recursion (an SPU runs its newest job first); under FIFO and priority a waiter takes the oldest
// queued job, so waits nest as deep as there are waiting jobs queued ahead of their children.
// A level takes about 800 bytes of the thread's 8 MB stack (RelWithDebInfo, measured).
constexpr uint32_t kMaxNesting = 4096;
// Frames kept with their local store once their job ended; deeper ones give it back.
constexpr uint32_t kCachedFrames = 16;

// How often the watch (see sleepUntilWork) looks at the awake SPUs.
constexpr uint64_t kWatchNs = 500'000;

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
            .count());
}

const std::vector<DmaInput> kNoInputs;
const std::vector<DmaOutput> kNoOutputs;

}  // namespace

using detail::JobRecord;

std::string_view strategyName(Strategy s) {
    switch (s) {
        case Strategy::kFifo: return "fifo";
        case Strategy::kWorkStealing: return "stealing";
        case Strategy::kPriority: return "priority";
    }
    return "unknown";
}

std::optional<Strategy> parseStrategy(std::string_view name) {
    for (Strategy s : {Strategy::kFifo, Strategy::kWorkStealing, Strategy::kPriority})
        if (strategyName(s) == name) return s;
    return std::nullopt;
}

SpuStats& SpuStats::operator+=(const SpuStats& o) {
    jobsRun += o.jobsRun;
    jobsFailed += o.jobsFailed;
    jobsSkipped += o.jobsSkipped;
    dmaGetBytes += o.dmaGetBytes;
    dmaPutBytes += o.dmaPutBytes;
    dmaTransfers += o.dmaTransfers;
    steals += o.steals;
    sleeps += o.sleeps;
    return *this;
}

SpuStats PoolStats::total() const {
    SpuStats t;
    for (const SpuStats& s : spu) t += s;
    return t;
}

JobCancelled::JobCancelled(const std::string& jobName)
    : std::runtime_error("job '" + (jobName.empty() ? std::string("job") : jobName) +
                         "' cancelled: the pool shut down before it started") {}

SpuPool::SpuPool(PoolOptions options)
    : m_spuCount(options.spus),
      m_strategy(options.strategy),
      m_defaultMode(options.defaultMode == ExecMode::kPoolDefault ? ExecMode::kStrict : options.defaultMode),
      m_trace(options.trace),
      m_spinNs(options.spinNs),
      // More SPUs awake than cores only take turns on them, and one that shares a core with a
      // thread that is submitting halves that thread's rate: while work keeps arriving from
      // outside, a core is left to the submitter; once it stops, the watch brings the rest in.
      m_awakeWhileFed(std::max(1, std::min(options.spus, static_cast<int>(std::thread::hardware_concurrency()) - 1))),
      m_awakeMax(std::max(1, std::min(options.spus, static_cast<int>(std::thread::hardware_concurrency())))),
      m_hooks(std::move(options.hooks)) {
    CHECK_MSG(m_spuCount >= 1 && m_spuCount <= kMaxSpus, "an SpuPool has 1 to 6 SPUs, not " << m_spuCount);
    m_scheduler = detail::makeScheduler(m_strategy, m_spuCount);
    m_records = std::make_unique<detail::RecordPool>(m_spuCount);
    for (int i = 0; i < m_spuCount; ++i) {
        m_spus.push_back(std::make_unique<detail::SpuState>());
        m_spus.back()->frame(0).localStore = std::make_unique_for_overwrite<detail::SpuFrame::LocalStore>();
    }
    for (int i = 0; i < m_spuCount; ++i) m_spus[static_cast<size_t>(i)]->thread = std::thread([this, i] { workerMain(i); });
}

SpuPool::~SpuPool() { shutdown(ShutdownMode::kDrain); }

int SpuPool::currentSpu() { return t_spu; }

template <typename Desc>
JobRecord* SpuPool::makeRecord(Desc&& job, DependencyCounter* signal, int spu) {
    CHECK_MSG(static_cast<bool>(job.entry), "job '" << job.name << "' has no entry point");
    JobRecord* r = m_records->allocate(spu);
    // The record is most likely in another SPU's cache: only store to its first line (a free
    // record's entry is empty, so it is constructed over without reading it), and the misses of
    // consecutive records overlap.
    ::new (static_cast<void*>(&r->entry)) JobEntry(std::forward<Desc>(job).entry);
    r->signal = signal;
    r->mode = job.mode == ExecMode::kPoolDefault ? m_defaultMode : job.mode;
    r->priority = job.priority;
    const LocalStoreSizes& ls = job.localStore;
    const bool cold = !job.name.empty() || !job.inputs.empty() || !job.outputs.empty() ||
                      (ls.code | ls.input | ls.output | ls.scratch | ls.stack) != 0;
    r->flags = cold ? JobRecord::kCold : 0;
    if (cold) {
        r->name = std::forward<Desc>(job).name;
        r->inputs = std::forward<Desc>(job).inputs;
        r->outputs = std::forward<Desc>(job).outputs;
        r->localStore = ls;
    }
    return r;
}

void SpuPool::submit(JobDesc job, Deps deps) {
    const int spu = t_pool == this ? t_spu : -1;
    CHECK_MSG(spu >= 0 || !m_idle.stopping.load(std::memory_order_relaxed),
              "submit() from outside the pool after shutdown() began");
    if (spu < 0) m_externalSubmits.fetch_add(1, std::memory_order_relaxed);
    JobRecord* r = makeRecord(std::move(job), deps.signal, spu);
    if (deps.signal != nullptr) deps.signal->add(1);
    r->next.store(nullptr, std::memory_order_relaxed);
    publish(r, r, 1, deps.waitFor, spu);
}

void SpuPool::submitList(std::span<const JobDesc> jobs, Deps deps) {
    if (jobs.empty()) return;
    const int spu = t_pool == this ? t_spu : -1;
    CHECK_MSG(spu >= 0 || !m_idle.stopping.load(std::memory_order_relaxed),
              "submitList() from outside the pool after shutdown() began");
    for (const JobDesc& job : jobs)
        CHECK_MSG(static_cast<bool>(job.entry), "job '" << job.name << "' has no entry point");
    CHECK_MSG(jobs.size() <= kMaxListJobs, "a job list holds at most " << kMaxListJobs << " jobs, not " << jobs.size());
    if (spu < 0) m_externalSubmits.fetch_add(1, std::memory_order_relaxed);
    JobRecord* first = nullptr;
    JobRecord* last = nullptr;
    for (const JobDesc& job : jobs) {
        JobRecord* r = makeRecord(job, deps.signal, spu);
        if (last != nullptr) last->next.store(r, std::memory_order_relaxed);
        else first = r;
        last = r;
    }
    last->next.store(nullptr, std::memory_order_relaxed);
    const auto count = static_cast<uint32_t>(jobs.size());
    if (deps.signal != nullptr) deps.signal->add(count);
    publish(first, last, count, deps.waitFor, spu);
}

void SpuPool::publish(JobRecord* first, JobRecord* last, uint32_t count, DependencyCounter* waitFor, int spu) {
    if (waitFor != nullptr) {
        for (JobRecord* r = first;; r = detail::asRecord(r->next.load(std::memory_order_relaxed))) {
            r->pool = this;
            if (r == last) break;
        }
        // Counted before parking, so no job is "released" before it is counted.
        m_parked.fetch_add(count, std::memory_order_seq_cst);
        std::exception_ptr upstream;
        if (waitFor->park(first, upstream)) return;
        m_parked.fetch_sub(count, std::memory_order_seq_cst);
        if (upstream) {
            for (JobRecord* r = first;; r = detail::asRecord(r->next.load(std::memory_order_relaxed))) {
                r->upstream = upstream;
                r->flags |= JobRecord::kUpstream;
                if (r == last) break;
            }
        }
    }
    enqueue(first, last, spu);
}

void SpuPool::enqueue(JobRecord* first, JobRecord* last, int fromSpu) {
    m_scheduler->push(first, last, fromSpu);
    notifyWork(fromSpu);
}

void SpuPool::enqueueReleased(JobRecord* first, JobRecord* last, uint32_t count, const std::exception_ptr& upstream) {
    if (upstream) {
        for (JobRecord* r = first;; r = detail::asRecord(r->next.load(std::memory_order_relaxed))) {
            r->upstream = upstream;
            r->flags |= JobRecord::kUpstream;
            if (r == last) break;
        }
    }
    enqueue(first, last, t_pool == this ? t_spu : -1);
    // After the push: a worker that sees no parked jobs also sees these queued. The last parked
    // jobs of a shutdown may make the pool quiescent after every SPU looked: wake them.
    if (m_parked.fetch_sub(count, std::memory_order_seq_cst) == count && m_idle.stopping.load(std::memory_order_seq_cst))
        wakeAll();
}

// The wake-up handshake. A worker going to sleep increments `sleepers`, clears `wakePending`
// and then looks at the queues once more; a submitter pushes (a sequentially consistent
// exchange) and then reads `spinning` and `sleepers`. Either the worker sees the job or the
// submitter sees the worker. `wakePending` keeps a burst of submissions to one futex wake: it is
// cleared by every worker entering or leaving sleep, and each of those then scans the queues.
//
// No SPU is woken while as many as allowed are awake and a watch is armed: the awake ones will
// get to the job, and if they stall (long or blocked jobs) the watch notices and joins in. The
// limit is one SPU per core but one for a submitter outside the pool (its core is left to it),
// one per core for a job submitting (it is one of the awake SPUs). The watch disarms before it
// looks at the queues, so a job whose wake was suppressed is seen.
void SpuPool::notifyWork(int fromSpu) {
    if (m_idle.spinning.load(std::memory_order_seq_cst) != 0) return;
    const int sleepers = m_idle.sleepers.load(std::memory_order_seq_cst);
    if (sleepers == 0) return;
    const int limit = fromSpu >= 0 ? m_awakeMax : m_awakeWhileFed;
    if (m_spuCount - sleepers >= limit && m_idle.watchArmed.load(std::memory_order_seq_cst)) return;
    if (m_idle.wakePending.load(std::memory_order_seq_cst) ||
        m_idle.wakePending.exchange(true, std::memory_order_seq_cst))
        return;
    m_idle.wokenFromInside.store(fromSpu >= 0, std::memory_order_relaxed);
    m_wakeups.fetch_add(1, std::memory_order_relaxed);
    m_epoch.fetch_add(1, std::memory_order_seq_cst);
    detail::futexWake(m_epoch, 1);
}

void SpuPool::wakeAll() {
    m_epoch.fetch_add(1, std::memory_order_seq_cst);
    detail::futexWake(m_epoch, INT_MAX);
}

uint64_t SpuPool::progress() const {
    uint64_t n = 0;
    for (const auto& s : m_spus)
        n += s->stats.jobsRun.load(std::memory_order_relaxed) + s->stats.jobsSkipped.load(std::memory_order_relaxed);
    return n;
}

bool SpuPool::quiescent() const {
    return m_parked.load(std::memory_order_seq_cst) == 0 && !m_scheduler->maybeHasWork();
}

JobRecord* SpuPool::findWork(int spu) {
    detail::Scheduler::PopInfo info;
    JobRecord* r = m_scheduler->pop(spu, info);
    if (info.stolen) detail::bump(m_spus[static_cast<size_t>(spu)]->stats.steals);
    // Jobs moved to this SPU's queue wait behind the one it is about to run: let an idle SPU
    // come and steal them rather than leave them there for as long as that job runs.
    // The moved jobs may have come from outside the pool (the inbox): they are not a job's
    // submissions, so the limit for a fed pool applies.
    if (info.movedWork) notifyWork(-1);
    return r;
}

JobRecord* SpuPool::spinForWork(int spu) {
    if (m_spinNs == 0) return nullptr;
    const uint64_t start = nowNs();
    for (uint32_t round = 1;; ++round) {
        for (int i = 0; i < kPollPauses; ++i) detail::cpuRelax();
        if (JobRecord* r = findWork(spu)) return r;
        if (m_idle.stopping.load(std::memory_order_relaxed)) return nullptr;
        if (round % kYieldRounds == 0) {
            const uint64_t before = nowNs();
            if (before - start >= m_spinNs) return nullptr;
            // Let a preempted submitter (or the job holder) run on an oversubscribed machine.
            std::this_thread::yield();
            // A yield that took long means another thread ran on this core: most likely the one
            // feeding us, which then waits for our yields. The scheduler keeps two spinning threads
            // where they are, even next to an idle core, so move off this core (at most once a
            // millisecond, and only where the thread may run elsewhere).
            const uint64_t after = nowNs();
            detail::SpuState& me = *m_spus[static_cast<size_t>(spu)];
            if (after - before > kSharedCoreNs && after >= me.nextMoveNs) {
                me.nextMoveNs = after + kMoveIntervalNs;
                moveOffThisCore(me);
            }
        }
    }
}

// An SPU that goes to sleep while others are awake becomes the watch if there is none: it
// sleeps with a timeout and, each time it expires, joins in if work is queued and either no SPU
// made progress since the last look (the awake ones are blocked or busy with long jobs), or
// nothing was submitted from outside meanwhile and fewer SPUs than cores are awake (the
// submitter is done, so its core is free). It stands down once every SPU is asleep.
//
// `asWatch`: the SPU was woken while as many as allowed are already awake; rather than compete
// with them it goes back to sleep as the watch, without the first look at the queues (the awake
// SPUs are on them; the watch looks on its first timeout).
void SpuPool::sleepUntilWork(int spu, bool asWatch) {
    detail::bump(m_spus[static_cast<size_t>(spu)]->stats.sleeps);
    const int sleepers = m_idle.sleepers.fetch_add(1, std::memory_order_seq_cst) + 1;
    m_idle.wakePending.store(false, std::memory_order_seq_cst);
    bool watch = sleepers < m_spuCount && !m_idle.watchArmed.load(std::memory_order_seq_cst) &&
                 !m_idle.watchArmed.exchange(true, std::memory_order_seq_cst);
    uint64_t seen = watch ? progress() : 0;
    uint64_t seenSubmits = m_externalSubmits.load(std::memory_order_relaxed);
    bool look = !(asWatch && watch);  // look at the queues before sleeping (the handshake's second half)
    for (;;) {
        const uint32_t epoch = m_epoch.load(std::memory_order_seq_cst);
        if (m_idle.stopping.load(std::memory_order_seq_cst) && quiescent()) break;
        if (look && m_scheduler->maybeHasWork()) break;
        if (detail::futexWait(m_epoch, epoch, watch ? kWatchNs : 0)) break;  // woken
        // The watch's timeout.
        const uint64_t now = progress();
        const bool stalled = now == seen;
        seen = now;
        const uint64_t submits = m_externalSubmits.load(std::memory_order_relaxed);
        const bool fed = submits != seenSubmits;
        seenSubmits = submits;
        if (m_scheduler->maybeHasWork()) {
            const int awake = m_spuCount - m_idle.sleepers.load(std::memory_order_seq_cst);
            if (stalled || (!fed && awake < m_awakeMax)) break;
            look = false;  // the awake SPUs are getting through it
            continue;
        }
        look = true;
        if (m_idle.sleepers.load(std::memory_order_seq_cst) == m_spuCount) {
            // Nobody left to watch. Disarm, then look again (above) before sleeping for good.
            watch = false;
            m_idle.watchArmed.store(false, std::memory_order_seq_cst);
        }
    }
    if (watch) m_idle.watchArmed.store(false, std::memory_order_seq_cst);
    m_idle.sleepers.fetch_sub(1, std::memory_order_seq_cst);
    m_idle.wakePending.store(false, std::memory_order_seq_cst);
    // Back as a spinner: it scans the queues before it may sleep again.
    m_idle.spinning.fetch_add(1, std::memory_order_seq_cst);
}

void SpuPool::workerMain(int spu) {
    t_spu = spu;
    t_pool = this;
    char name[16];
    std::snprintf(name, sizeof name, "SPU%d", spu);
    pthread_setname_np(pthread_self(), name);
    // The watch's timed waits end when asked, not up to 50 µs later.
    prctl(PR_SET_TIMERSLACK, 1000UL, 0UL, 0UL, 0UL);
    if (m_trace != nullptr) m_trace->nameCurrentThread(name);
    detail::SpuState& me = *m_spus[static_cast<size_t>(spu)];
    me.haveAffinity = pthread_getaffinity_np(pthread_self(), sizeof me.affinity, &me.affinity) == 0;

    bool spinning = false;
    for (;;) {
        JobRecord* job = findWork(spu);
        if (job == nullptr) {
            // Nothing at hand: publish batched completions before looking further.
            flushSignal(me);
            if (!spinning) {
                int s = m_idle.spinning.load(std::memory_order_relaxed);
                while (s < m_awakeWhileFed && !spinning)
                    spinning = m_idle.spinning.compare_exchange_weak(s, s + 1, std::memory_order_seq_cst);
            }
            if (spinning) job = spinForWork(spu);
        }
        if (job != nullptr) {
            if (spinning) {
                spinning = false;
                // The last spinner found work: if more is queued, wake another to look for it.
                if (m_idle.spinning.fetch_sub(1, std::memory_order_seq_cst) == 1 && m_scheduler->maybeHasWork())
                    notifyWork(m_idle.wokenFromInside.load(std::memory_order_relaxed) ? spu : -1);
            }
            execute(spu, job);
            continue;
        }
        if (spinning) {
            spinning = false;
            m_idle.spinning.fetch_sub(1, std::memory_order_seq_cst);
        }
        if (m_idle.stopping.load(std::memory_order_seq_cst) && quiescent()) break;
        sleepUntilWork(spu, false);
        // Woken beyond the SPUs a pool fed from outside keeps awake, with nobody watching: watch
        // instead. (A wake-up asked for by a job is allowed one SPU per core.)
        const int limit = m_idle.wokenFromInside.load(std::memory_order_relaxed) ? m_awakeMax : m_awakeWhileFed;
        if (m_spuCount - m_idle.sleepers.load(std::memory_order_seq_cst) > limit &&
            !m_idle.watchArmed.load(std::memory_order_seq_cst) && !m_idle.stopping.load(std::memory_order_seq_cst)) {
            m_idle.spinning.fetch_sub(1, std::memory_order_seq_cst);
            sleepUntilWork(spu, true);
        }
        spinning = true;
    }
    if (spinning) m_idle.spinning.fetch_sub(1, std::memory_order_seq_cst);
    flushSignal(me);
    wakeAll();  // the others see quiescence too
    t_pool = nullptr;
    t_spu = -1;
}

std::exception_ptr SpuPool::helpUntilDone(DependencyCounter& c) {
    SpuPool& pool = *t_pool;
    const int spu = t_spu;
    detail::SpuState& me = *pool.m_spus[static_cast<size_t>(spu)];
    // Completions this SPU still owes may be what `c` waits for.
    pool.flushSignal(me);
    for (uint32_t idle = 1; !c.done();) {
        if (me.depth < kMaxNesting) {
            if (JobRecord* job = pool.findWork(spu)) {
                pool.execute(spu, job);
                idle = 1;
                continue;
            }
            pool.flushSignal(me);
            if (c.done()) break;
        }
        // Nothing to run: the rest of `c`'s work runs elsewhere (or waits on a counter).
        for (int i = 0; i < kPollPauses; ++i) detail::cpuRelax();
        if (++idle % kYieldRounds == 0) std::this_thread::yield();
    }
    if ((c.m_state.load(std::memory_order_acquire) & DependencyCounter::kError) == 0) return nullptr;
    return c.error();
}

void SpuPool::flushSignal(detail::SpuState& spu) {
    if (spu.pendingSignal == nullptr) return;
    DependencyCounter* c = spu.pendingSignal;
    const uint32_t n = spu.pendingCount;
    spu.pendingSignal = nullptr;
    spu.pendingCount = 0;
    c->signalMany(n);
}

void SpuPool::execute(int spu, JobRecord* job) {
    detail::SpuState& me = *m_spus[static_cast<size_t>(spu)];
    if (me.pendingSignal != nullptr && me.pendingSignal != job->signal) flushSignal(me);

    std::exception_ptr error;
    const bool cold = (job->flags & JobRecord::kCold) != 0;
    detail::SpuState::Frame& frame = me.frame(me.depth);
    if ((job->flags & JobRecord::kUpstream) != 0) {
        error = job->upstream;
        detail::bump(me.stats.jobsSkipped);
    } else if (m_idle.cancelling.load(std::memory_order_relaxed)) {
        error = std::make_exception_ptr(JobCancelled(cold ? job->name : std::string()));
        detail::bump(me.stats.jobsSkipped);
    } else {
        JobContext ctx;
        ctx.m_spu = spu;
        ctx.m_mode = job->mode;
        ctx.m_pool = this;
        ctx.m_inputs = cold ? &job->inputs : &kNoInputs;
        ctx.m_outputs = cold ? &job->outputs : &kNoOutputs;
        if (cold) ctx.m_name = job->name;
        const bool tracing = m_trace != nullptr && m_trace->enabled();
        const uint64_t start = tracing ? m_trace->nowNs() : 0;
        // A wait inside the entry point runs other jobs on this SPU, one frame deeper.
        const uint32_t depth = me.depth;
        me.depth = depth + 1;
        try {
            if (job->mode == ExecMode::kStrict) {
                runStrict(frame, *job, ctx);
            } else {
                if (cold && job->localStore.scratch != 0) {
                    if (frame.directScratch.size() < job->localStore.scratch)
                        frame.directScratch.resize(job->localStore.scratch);
                    ctx.m_scratch = {frame.directScratch.data(), job->localStore.scratch};
                }
                job->entry(ctx);
            }
        } catch (...) {
            error = std::current_exception();
        }
        me.depth = depth;
        if (depth >= kCachedFrames) frame.localStore.reset();
        detail::bump(me.stats.jobsRun);
        if (error) detail::bump(me.stats.jobsFailed);
        if (ctx.m_dmaTransfers != 0) {
            detail::bump(me.stats.dmaGetBytes, ctx.m_dmaGetBytes);
            detail::bump(me.stats.dmaPutBytes, ctx.m_dmaPutBytes);
            detail::bump(me.stats.dmaTransfers, ctx.m_dmaTransfers);
        }
        if (tracing) {
            const std::string_view name = cold && !job->name.empty() ? std::string_view(job->name) : "job";
            m_trace->complete(name, "spu", start, m_trace->nowNs() - start,
                              {{"spu", spu},
                               {"dma_get_bytes", static_cast<int64_t>(ctx.m_dmaGetBytes)},
                               {"dma_put_bytes", static_cast<int64_t>(ctx.m_dmaPutBytes)},
                               {"failed", error ? 1 : 0}});
        }
    }
    finish(spu, job, std::move(error));
}

void SpuPool::runStrict(detail::SpuFrame& spu, JobRecord& job, JobContext& ctx) {
    if (!spu.localStore) spu.localStore = std::make_unique_for_overwrite<detail::SpuFrame::LocalStore>();
    std::byte* ls = spu.localStore->bytes;
    ctx.m_localStore = {ls, kLocalStoreBytes};
    if ((job.flags & JobRecord::kCold) == 0) {
        job.entry(ctx);
        return;
    }
    // Checks every rule before anything moves: a job that breaks one has no effect.
    const detail::LocalStoreLayout layout = detail::layoutLocalStore(job, spu.inputOffsets, spu.outputOffsets);
    ctx.m_inputOffsets = spu.inputOffsets.data();
    ctx.m_outputOffsets = spu.outputOffsets.data();
    ctx.m_scratch = {ls + layout.scratchBase, job.localStore.scratch};
    for (size_t i = 0; i < job.inputs.size(); ++i) {  // DMA get
        const DmaInput& in = job.inputs[i];
        if (in.size == 0) continue;
        std::memcpy(ls + spu.inputOffsets[i], in.ea, in.size);
        ctx.m_dmaGetBytes += in.size;
        ++ctx.m_dmaTransfers;
    }
    job.entry(ctx);
    for (size_t i = 0; i < job.outputs.size(); ++i) {  // DMA put
        const DmaOutput& out = job.outputs[i];
        if (out.size == 0) continue;
        std::memcpy(out.ea, ls + spu.outputOffsets[i], out.size);
        ctx.m_dmaPutBytes += out.size;
        ++ctx.m_dmaTransfers;
    }
}

void SpuPool::finish(int spu, JobRecord* job, std::exception_ptr error) {
    detail::SpuState& me = *m_spus[static_cast<size_t>(spu)];
    DependencyCounter* signal = job->signal;
    // The descriptor (and whatever its entry captured) is gone before anyone hears of the end.
    job->clear();
    m_records->release(spu, job);
    if (signal == nullptr) {
        if (error) recordUnobserved(std::move(error));
        return;
    }
    if (error) signal->setError(std::move(error));
    if (me.pendingSignal != signal) {
        flushSignal(me);
        me.pendingSignal = signal;
    }
    if (++me.pendingCount >= kSignalBatch) flushSignal(me);
}

void SpuPool::recordUnobserved(std::exception_ptr error) {
    std::lock_guard lock(m_unobservedMutex);
    if (!m_unobserved) m_unobserved = std::move(error);
}

std::exception_ptr SpuPool::takeUnobservedError() {
    std::lock_guard lock(m_unobservedMutex);
    return std::exchange(m_unobserved, nullptr);
}

PoolStats SpuPool::stats() const {
    PoolStats p;
    p.wakeups = m_wakeups.load(std::memory_order_relaxed);
    for (const auto& s : m_spus) {
        const auto& c = s->stats;
        SpuStats v;
        v.jobsRun = c.jobsRun.load(std::memory_order_relaxed);
        v.jobsFailed = c.jobsFailed.load(std::memory_order_relaxed);
        v.jobsSkipped = c.jobsSkipped.load(std::memory_order_relaxed);
        v.dmaGetBytes = c.dmaGetBytes.load(std::memory_order_relaxed);
        v.dmaPutBytes = c.dmaPutBytes.load(std::memory_order_relaxed);
        v.dmaTransfers = c.dmaTransfers.load(std::memory_order_relaxed);
        v.steals = c.steals.load(std::memory_order_relaxed);
        v.sleeps = c.sleeps.load(std::memory_order_relaxed);
        p.spu.push_back(v);
    }
    return p;
}

void SpuPool::shutdown(ShutdownMode mode) {
    CHECK_MSG(t_pool != this, "SpuPool::shutdown() from inside one of its own jobs");
    std::lock_guard lock(m_shutdownMutex);
    if (m_joined) return;
    if (mode == ShutdownMode::kCancel) m_idle.cancelling.store(true, std::memory_order_seq_cst);
    m_idle.stopping.store(true, std::memory_order_seq_cst);
    if (m_hooks.onShutdownStarted) m_hooks.onShutdownStarted();
    wakeAll();
    for (auto& s : m_spus) s->thread.join();
    m_joined = true;
}

// --- JobContext -------------------------------------------------------------------------------

std::span<const std::byte> JobContext::input(size_t i) const {
    CHECK_LT(i, m_inputs->size());
    const DmaInput& e = (*m_inputs)[i];
    if (m_mode == ExecMode::kStrict) return {m_localStore.data() + m_inputOffsets[i], e.size};
    return {static_cast<const std::byte*>(e.ea), e.size};
}

std::span<std::byte> JobContext::output(size_t i) const {
    CHECK_LT(i, m_outputs->size());
    const DmaOutput& e = (*m_outputs)[i];
    if (m_mode == ExecMode::kStrict) return {m_localStore.data() + m_outputOffsets[i], e.size};
    return {static_cast<std::byte*>(e.ea), e.size};
}

namespace {

std::string contextLabel(std::string_view name, const char* op) {
    return "job '" + (name.empty() ? std::string("job") : std::string(name)) + "': " + op;
}

// Strict mode: the local-store side must lie inside this SPU's local store.
uint64_t localOffset(std::span<std::byte> ls, const void* local, uint32_t size, std::string_view name, const char* op) {
    const auto base = reinterpret_cast<uintptr_t>(ls.data());
    const auto p = reinterpret_cast<uintptr_t>(local);
    if (p < base || p + size > base + ls.size())
        throw DmaError(DmaRule::kLocalStoreRange, contextLabel(name, op) + " of " + std::to_string(size) +
                                                      " bytes: the local-store side is outside the SPU's 256 KB");
    return p - base;
}

}  // namespace

void JobContext::dmaGet(void* local, const void* ea, uint32_t size) {
    if (m_mode == ExecMode::kStrict) {
        const uint64_t off = localOffset(m_localStore, local, size, m_name, "dmaGet");
        if (!dmaTransferValid(ea, off, size)) checkDmaTransfer(ea, off, size, contextLabel(m_name, "dmaGet"));
    }
    if (size != 0) std::memcpy(local, ea, size);
    m_dmaGetBytes += size;
    ++m_dmaTransfers;
}

void JobContext::dmaPut(void* ea, const void* local, uint32_t size) {
    if (m_mode == ExecMode::kStrict) {
        const uint64_t off = localOffset(m_localStore, local, size, m_name, "dmaPut");
        if (!dmaTransferValid(ea, off, size)) checkDmaTransfer(ea, off, size, contextLabel(m_name, "dmaPut"));
    }
    if (size != 0) std::memcpy(ea, local, size);
    m_dmaPutBytes += size;
    ++m_dmaTransfers;
}

}  // namespace cf::jobs
