#include "display/runner.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "cmdbuf/args.h"
#include "cmdbuf/decoder.h"
#include "common/check.h"
#include "display/labels.h"
#include "display/testing/rng.h"
#include "display/rsx_fence_labels.h"
#include "jobs/spu_pool.h"

namespace cf::display {

namespace {

using namespace std::chrono_literals;
namespace args = cmdbuf::args;

// IO layout: the main lists in the first MiB (two halves, frame f in half f % 2), the allocator's
// memory from the second.
constexpr uint32_t kMainIo = 0;
constexpr uint32_t kMainBytes = 1u << 20;
constexpr uint32_t kHalfBytes = kMainBytes / 2;
constexpr uint32_t kEndIo = kMainBytes - 16;  // chained runs: put, reached only when the run ends
constexpr uint32_t kAllocIo = 1u << 20;
constexpr uint32_t kSlotWords = 1 + alloc::CommandAllocator::kSyncWords + 4;  // slot, epilogue, slot label
constexpr uint32_t kListOverheadWords = 4 + 2 * alloc::CommandAllocator::kSyncWords + 8;

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

using testing::mix;
using testing::Rng;

void spinFor(uint64_t ns) {  // a delay, never synchronisation
    const uint64_t end = nowNs() + ns;
    while (nowNs() < end) std::this_thread::yield();
}

// Hashes the rendering commands of a fetch batch: from its first word to the first flow word
// (where the front end leaves the batch). The allocator's own commands (semaphores, fences) and
// flow words depend on where memory was placed, not on the frame, so they are left out.
struct HashVisitor : cmdbuf::DecoderVisitor {
    uint64_t hash = 0;
    uint64_t commands = 0;
    bool stop = false;
    bool onMethod(size_t, const cmdbuf::MethodCall& c) {
        using M = cmdbuf::Method;
        switch (c.method) {
            case M::NV4097_SET_SEMAPHORE_OFFSET:
            case M::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE:
            case M::NV406E_SEMAPHORE_OFFSET:
            case M::NV406E_SEMAPHORE_RELEASE: return true;
            default: break;
        }
        hash = mix(hash ^ (uint64_t{c.address} << 32 | c.value));
        ++commands;
        return true;
    }
    void onJump(size_t, uint32_t, bool) { stop = true; }
    void onCall(size_t, uint32_t) { stop = true; }
    void onReturn(size_t) { stop = true; }
    void onInvalid(size_t, uint32_t) { stop = true; }
};

// Claims go to the checker and to the frame's tally of distinct blocks.
class ClaimFanOut final : public alloc::ClaimListener {
public:
    alloc::ReuseChecker* checker = nullptr;
    void onClaim(const alloc::ClaimInfo& info) override {
        if (info.block >= 0 && static_cast<size_t>(info.block) < m_used.size())
            m_used[static_cast<size_t>(info.block)].store(true, std::memory_order_relaxed);
        if (checker) checker->onClaim(info);
    }
    void onTrim(uint32_t io, uint32_t bytes) override {
        if (checker) checker->onTrim(io, bytes);
    }
    uint64_t takeBlocksUsed() {
        uint64_t n = 0;
        for (auto& b : m_used) n += b.exchange(false, std::memory_order_relaxed);
        return n;
    }

private:
    std::array<std::atomic<bool>, alloc::kLabelCount> m_used{};
};

// The runner's view of the RSX: stress delays, pacing, the checker, the stream hash; then the
// caller's observer.
class RunnerObserver final : public gpu::RsxObserver {
public:
    explicit RunnerObserver(const RunnerConfig& c) : m_cfg(c), m_rng{mix(c.noise.seed ^ 0x5253580000000000ull)} {}
    // Before the RSX runs.
    void attach(gpu::Rsx* rsx, alloc::ReuseChecker* checker, uint32_t allocIo, uint64_t allocBytes) {
        m_rsx = rsx;
        m_checker = checker;
        m_allocIo = allocIo;
        m_allocBytes = allocBytes;
    }

    void onFetchBatch(uint32_t io, uint32_t bytes, uint64_t opsIssued) override {
        // A slow RSX: the delay comes before the checker hears of the batch, so the chunk the
        // front end is in stays "being read" meanwhile — the window a too-early free would hit.
        if (m_cfg.noise.maxRsxDelayUs && m_rng.below(std::max(1u, m_cfg.noise.rsxDelayEvery)) == 0)
            spinFor(uint64_t{m_rng.below(m_cfg.noise.maxRsxDelayUs + 1)} * 1000);
        if (m_cfg.paceRsx && m_rsx) pace();
        if (m_checker) m_checker->onFetch(io, opsIssued);
        if (m_cfg.hashStream && m_rsx) hashBatch(io, bytes);
        if (m_cfg.observer) m_cfg.observer->onFetchBatch(io, bytes, opsIssued);
    }
    void onRead(gpu::Location location, uint32_t offset, uint32_t bytes) override {
        if (m_checker && location == gpu::Location::kMain && offset >= m_allocIo && offset - m_allocIo < m_allocBytes)
            m_checker->onRead(offset, bytes);
        if (m_cfg.observer) m_cfg.observer->onRead(location, offset, bytes);
    }
    void onRetire(uint64_t opsRetired) override {
        if (m_checker) m_checker->onRetire(opsRetired);
        if (m_cfg.observer) m_cfg.observer->onRetire(opsRetired);
    }
    void onLabelWrite(uint32_t index, uint32_t value, gpu::LabelWriter writer) override {
        if (m_cfg.observer) m_cfg.observer->onLabelWrite(index, value, writer);
    }
    void onDraw(const gpu::DrawCounters& counters) override {
        if (m_cfg.observer) m_cfg.observer->onDraw(counters);
    }

    uint64_t hash() const { return m_visitor.hash; }
    uint64_t commands() const { return m_visitor.commands; }

private:
    // The modelled-GPU mode at the model's speed: a batch may start only once the wall time since
    // the previous one covers the model time charged since. Starvation charges no cycles, so an
    // RSX that waited builds no credit to burst with.
    void pace() {
        const uint64_t model = m_rsx->gpuTimeNs();
        uint64_t now = nowNs();
        if (m_paceWallNs) {
            const uint64_t due = m_paceWallNs + (model - m_paceModelNs);
            if (due > now) {
                spinFor(due - now);
                now = due;
            }
        }
        m_paceWallNs = now;
        m_paceModelNs = model;
    }

    void hashBatch(uint32_t io, uint32_t bytes) {
        const uint32_t* src = reinterpret_cast<const uint32_t*>(m_rsx->memory().translateIo(io, bytes));
        if (!src) return;
        m_words.resize(bytes / 4);
        for (size_t i = 0; i < m_words.size(); ++i)
            m_words[i] = std::atomic_ref<const uint32_t>(src[i]).load(std::memory_order_acquire);
        m_visitor.stop = false;
        size_t at = 0;
        while (at < m_words.size() && !m_visitor.stop) {
            const size_t n = cmdbuf::decodePacket(std::span<const uint32_t>(m_words).subspan(at), m_visitor, at);
            if (n == 0) break;  // a partial packet: the next batch starts at its header
            at += n;
        }
    }

    const RunnerConfig& m_cfg;
    alloc::ReuseChecker* m_checker = nullptr;
    uint32_t m_allocIo = 0;
    uint64_t m_allocBytes = 0;
    gpu::Rsx* m_rsx = nullptr;
    Rng m_rng;
    HashVisitor m_visitor;
    std::vector<uint32_t> m_words;
    uint64_t m_paceWallNs = 0, m_paceModelNs = 0;
};

// One frame's lists in flight.
struct FrameWork {
    uint64_t frame = 0;
    const std::vector<ListJob>* jobs = nullptr;
    std::vector<ListJob> owned;  // chained runs keep the frame's jobs here
    std::vector<uint32_t> slotIo;
    uint64_t firstSequence = 0;
    std::atomic<uint64_t> words{0}, dataWords{0}, chunks{0}, failures{0};
    std::mutex errorMutex;
    std::optional<Error> firstError;  // under errorMutex: written by the SPU jobs, read by the PPU
    jobs::DependencyCounter done;

    // The first list error, read under the lock (the PPU may read while an SPU job, or a job
    // whose completion the PPU has not yet observed through `done`, writes it).
    std::optional<Error> error() {
        std::lock_guard lk(errorMutex);
        return firstError;
    }
};

}  // namespace

class DisplayRunner::Impl {
public:
    explicit Impl(const RunnerConfig& c) : m_cfg(c) {
        CHECK(c.spus >= 1 && c.spus <= jobs::kMaxSpus);
        alloc::AllocatorConfig ac = c.alloc;
        ac.firstLabel = labels::kFirstBlock;
        ac.frameLabel = labels::kFrameFence;
        ac.ioBase = kAllocIo;
        ac.watchdog = std::chrono::milliseconds(c.watchdogMs);
        ac.listener = &m_fanOut;
        if (ac.kind == alloc::StrategyKind::kFencedBlocks) {
            CHECK(ac.blockCount >= 2 && ac.blockCount <= labels::kMaxBlocks);
        } else if (ac.regionBytes == 0) {
            // Ring and double buffer: at least 8 MiB (the double buffer splits it in two halves).
            ac.regionBytes = std::max(size_t{ac.blockBytes} * ac.blockCount, size_t{8} << 20);
        }

        // The observer exists before the RSX that calls it; the checker needs the allocator's
        // region, which exists after the RSX (its labels live there), so it is attached last.
        m_observer = std::make_unique<RunnerObserver>(m_cfg);
        gpu::RsxConfig rc;
        rc.localMemoryBytes = c.localMemoryBytes;
        rc.watchdog = std::chrono::milliseconds(c.watchdogMs);
        rc.programs = c.programs;
        rc.rasterThreads = c.rasterThreads;
        rc.zcull = c.zcull;
        rc.trace = c.trace;
        rc.observer = m_observer.get();
        rc.name = "RSX";
        m_rsx = std::make_unique<gpu::Rsx>(rc);
        m_labels = std::make_unique<RsxFenceLabels>(m_rsx->memory());
        m_alloc = alloc::CommandAllocator::create(ac, *m_labels);
        if (c.checkReuse) {
            m_checker = std::make_unique<alloc::ReuseChecker>(kAllocIo, m_alloc->regionBytes());
            m_fanOut.checker = m_checker.get();
        }
        m_observer->attach(m_rsx.get(), m_checker.get(), kAllocIo, m_alloc->regionBytes());

        m_main.reset(static_cast<uint32_t*>(std::aligned_alloc(4096, kMainBytes)));
        std::fill_n(m_main.get(), kMainBytes / 4, 0u);
        CHECK(m_rsx->memory().mapMainMemory(kMainIo, m_main.get(), kMainBytes).ok());
        CHECK(m_rsx->memory().mapMainMemory(kAllocIo, m_alloc->regionHost(), m_alloc->regionBytes()).ok());
        m_alloc->initLabels();
        for (uint32_t l : {labels::kFrameStart, labels::kSlotsConsumed, labels::kFrameDone}) m_labels->store(l, 0);
        m_rsx->setGetPut(kMainIo, kMainIo);

        jobs::PoolOptions po;
        po.spus = c.spus;
        po.defaultMode = jobs::ExecMode::kDirect;
        po.trace = c.trace;
        m_pool = std::make_unique<jobs::SpuPool>(po);
    }

    ~Impl() {
        m_pool->shutdown();
        (void)m_rsx->waitIdle(std::chrono::milliseconds(m_cfg.watchdogMs));
    }

    Result<FrameListStats> runFrame(const std::vector<ListJob>& jobs, std::span<const jobs::JobDesc> afterLists);
    ChainedResult runChained(uint64_t frames, double seconds, const FrameSource& source);

    uint32_t* host(uint32_t io) { return m_main.get() + io / 4; }
    bool faulted() const { return m_rsx->fault().has_value(); }

    // Writes frame `work.frame`'s main list into its half; returns put (kick) or the IO of the
    // next-frame slot (chained). Fills work.slotIo.
    Result<uint32_t> writeMainList(FrameWork& work, bool chained);
    // Queues the frame's jobs in slot order (each pool task runs the oldest list not started).
    bool submitJobs(FrameWork& work, uint64_t& waitedNs);
    void runList(int spu);
    bool waitUntil(const std::function<bool()>& ready, uint64_t& waitedNs);
    std::optional<Error> faultError() const;

    const RunnerConfig m_cfg;
    ClaimFanOut m_fanOut;
    std::unique_ptr<alloc::ReuseChecker> m_checker;
    std::unique_ptr<RunnerObserver> m_observer;
    std::unique_ptr<gpu::Rsx> m_rsx;
    std::unique_ptr<RsxFenceLabels> m_labels;
    std::unique_ptr<alloc::CommandAllocator> m_alloc;
    struct FreeDeleter {
        void operator()(uint32_t* p) const { std::free(p); }
    };
    std::unique_ptr<uint32_t, FreeDeleter> m_main;
    std::unique_ptr<jobs::SpuPool> m_pool;
    uint64_t m_frames = 0;    // frames run so far
    uint64_t m_sequence = 0;  // sub-lists queued so far

    // The lists not yet started, in slot order.
    struct Pending {
        FrameWork* work;
        uint32_t index;
    };
    std::mutex m_queueMutex;
    std::deque<Pending> m_queue;
};

bool DisplayRunner::Impl::waitUntil(const std::function<bool()>& ready, uint64_t& waitedNs) {
    const uint64_t t0 = nowNs();
    uint32_t n = 0;
    bool ok = true;
    while (!ready()) {
        if (faulted() || nowNs() - t0 > uint64_t{m_cfg.watchdogMs} * 1'000'000) {
            ok = false;
            break;
        }
        if (++n < 64) std::this_thread::yield();
        else std::this_thread::sleep_for(20us);
    }
    waitedNs += nowNs() - t0;
    return ok;
}

Result<uint32_t> DisplayRunner::Impl::writeMainList(FrameWork& work, bool chained) {
    const std::vector<ListJob>& jobs = *work.jobs;
    const uint32_t base = kMainIo + static_cast<uint32_t>(work.frame % 2) * kHalfBytes;
    const size_t listWords = kListOverheadWords + jobs.size() * kSlotWords;
    if (listWords * 4 > kHalfBytes)
        return Error{"too many display-list jobs", "main list",
                     std::to_string(jobs.size()) + " slots do not fit in " + std::to_string(kHalfBytes >> 10) + " KiB"};
    std::vector<uint32_t> staging(listWords, 0);
    cmdbuf::CommandWriter w(std::span<uint32_t>(staging), base);
    CHECK(w.put(args::NV406E_SEMAPHORE_OFFSET{labels::kFrameStart * alloc::kLabelStride}));
    CHECK(w.put(args::NV406E_SEMAPHORE_RELEASE{static_cast<uint32_t>(work.frame + 1)}));
    work.slotIo.resize(jobs.size());
    for (size_t i = 0; i < jobs.size(); ++i) {
        work.slotIo[i] = w.jumpToSelf();
        CHECK(w.nop(alloc::CommandAllocator::kSyncWords));  // the list epilogue goes here
        CHECK(w.put(args::NV406E_SEMAPHORE_OFFSET{labels::kSlotsConsumed * alloc::kLabelStride}));
        CHECK(w.put(args::NV406E_SEMAPHORE_RELEASE{static_cast<uint32_t>(work.firstSequence + i + 1)}));
    }
    m_alloc->writeFrameEnd(w, work.frame);
    CHECK(w.put(args::NV4097_SET_SEMAPHORE_OFFSET{labels::kFrameDone * alloc::kLabelStride}));
    CHECK(w.put(args::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{alloc::backEndArgument(static_cast<uint32_t>(work.frame + 1))}));
    const uint32_t end = chained ? w.jumpToSelf() : w.offset();
    CHECK(!w.overflowed());
    alloc::CommandAllocator::publish(host(base), w.written());
    work.words.fetch_add(w.size(), std::memory_order_relaxed);
    return end;
}

void DisplayRunner::Impl::runList(int spu) {
    Pending p;
    {
        std::lock_guard lk(m_queueMutex);
        CHECK(!m_queue.empty());
        p = m_queue.front();
        m_queue.pop_front();
    }
    FrameWork& work = *p.work;
    const ListJob& job = (*work.jobs)[p.index];
    const uint64_t seq = work.firstSequence + p.index;
    const uint32_t slotIo = work.slotIo[p.index];
    if (m_cfg.noise.maxJobDelayUs) {
        Rng t{mix(m_cfg.noise.seed * 0x100000001B3ull ^ seq)};
        spinFor(uint64_t{t.below(m_cfg.noise.maxJobDelayUs + 1)} * 1000);
    }
    alloc::WriterId id{work.frame, p.index, seq, p.index + 1 == work.jobs->size(), spu, job.name};
    alloc::SubListWriter w(*m_alloc, id, alloc::ListSlot{host(slotIo), host(slotIo + 4), slotIo + 4});
    Status s = w.begin();
    if (s) s = job.write(w, spu);
    if (w.begun()) {
        // Also after a failure: what was written is closed so the RSX is never left waiting.
        const Status f = w.finish();
        if (s) s = f;
        work.words.fetch_add(w.wordsWritten(), std::memory_order_relaxed);
        work.dataWords.fetch_add(w.dataWords(), std::memory_order_relaxed);
        work.chunks.fetch_add(w.chunks(), std::memory_order_relaxed);
    } else {
        // No memory at all: the slot becomes a NOP and the RSX moves on.
        std::atomic_ref<uint32_t>(*host(slotIo)).store(0, std::memory_order_release);
    }
    m_alloc->listFinished(seq);
    if (!s) {
        work.failures.fetch_add(1, std::memory_order_relaxed);
        std::lock_guard lk(work.errorMutex);
        if (!work.firstError) {
            Error e = s.error();
            e.where = job.name + (e.where.empty() ? "" : ": " + e.where);
            work.firstError = e;
        }
    }
}

bool DisplayRunner::Impl::submitJobs(FrameWork& work, uint64_t& waitedNs) {
    const size_t n = work.jobs->size();
    for (size_t i = 0; i < n; ++i) {
        const uint64_t seq = work.firstSequence + i;
        if (m_cfg.window && seq >= m_cfg.window &&
            !waitUntil([&] { return uint64_t{m_labels->load(labels::kSlotsConsumed)} + m_cfg.window > seq; }, waitedNs)) {
            // The RSX stopped (a fault) or the watchdog passed: the remaining lists are dropped,
            // their slots become NOPs so nothing waits on them.
            for (size_t k = i; k < n; ++k) {
                std::atomic_ref<uint32_t>(*host(work.slotIo[k])).store(0, std::memory_order_release);
                m_alloc->listFinished(work.firstSequence + k);
            }
            work.failures.fetch_add(n - i, std::memory_order_relaxed);
            std::lock_guard lk(work.errorMutex);
            if (!work.firstError)
                work.firstError = Error{"lists dropped", "PPU", "the RSX did not consume earlier lists within the watchdog",
                                        ExitCode::kGpuFault};
            return false;
        }
        {
            std::lock_guard lk(m_queueMutex);
            m_queue.push_back({&work, static_cast<uint32_t>(i)});
        }
        jobs::JobDesc jd;
        jd.name = (*work.jobs)[i].name;
        Impl* self = this;
        jd.entry = [self](jobs::JobContext& ctx) { self->runList(ctx.spu()); };
        m_pool->submit(std::move(jd), {.signal = &work.done});
    }
    return true;
}

std::optional<Error> DisplayRunner::Impl::faultError() const {
    if (auto f = m_rsx->fault()) {
        char where[64];
        std::snprintf(where, sizeof where, "get=0x%08x word=0x%08x", f->get, f->word);
        return Error{std::string("the RSX faulted (") + gpu::faultKindName(f->kind) + ")", where, f->message, ExitCode::kGpuFault};
    }
    return std::nullopt;
}

Result<FrameListStats> DisplayRunner::Impl::runFrame(const std::vector<ListJob>& jobs, std::span<const jobs::JobDesc> afterLists) {
    FrameWork work;
    work.frame = m_frames++;
    work.jobs = &jobs;
    work.firstSequence = m_sequence;
    m_sequence += jobs.size();
    FrameListStats st;
    const uint64_t t0 = nowNs();
    const gpu::RsxCounters c0 = m_rsx->counters();
    const alloc::AllocatorStats a0 = m_alloc->stats();
    if (Status s = m_alloc->beginFrame(work.frame); !s) return s.error();

    // The RSX is idle at the end of the previous frame's list.
    auto end = writeMainList(work, false);
    if (!end) {
        for (size_t i = 0; i < jobs.size(); ++i) m_alloc->listFinished(work.firstSequence + i);
        return end.error();
    }
    const uint32_t base = kMainIo + static_cast<uint32_t>(work.frame % 2) * kHalfBytes;
    m_rsx->setGetPut(base, base);
    m_rsx->setPut(*end);  // the RSX starts now and spins on the first slot until its list is linked

    uint64_t waited = 0;
    submitJobs(work, waited);
    // The frame's other SPU jobs wait (parked, holding no SPU) until every list job finished.
    jobs::DependencyCounter afterDone;
    if (!afterLists.empty()) m_pool->submitList(afterLists, {.signal = &afterDone, .waitFor = &work.done});
    // While the jobs run: a violation or a fault stops the frame at once (waiting claims fail, the
    // RSX stops), instead of leaving SPUs and the RSX to wait out their watchdogs on memory that
    // may no longer hold what they expect.
    while (!work.done.done()) {
        if (!m_alloc->aborted() && ((m_checker && m_checker->violationCount() > 0) || faulted())) {
            m_alloc->abort();
            if (!faulted()) m_rsx->raiseHang("stopped: the reuse checker found a violation");
        }
        std::this_thread::sleep_for(50us);
    }
    // The handoff jobs: an RSX fault or a violation ends them too (they watch the RSX while they
    // wait for its label); one that failed stops the RSX, which would wait for it.
    std::exception_ptr afterError;
    if (!afterLists.empty()) {
        while (!afterDone.done()) {
            if (!m_alloc->aborted() && m_checker && m_checker->violationCount() > 0) {
                m_alloc->abort();
                if (!faulted()) m_rsx->raiseHang("stopped: the reuse checker found a violation");
            }
            std::this_thread::sleep_for(50us);
        }
        afterError = afterDone.waitNoThrow();
    }
    if (std::exception_ptr e = work.done.waitNoThrow()) {
        work.done.reset();
        std::string why = "unknown exception";
        try {
            std::rethrow_exception(e);
        } catch (const std::exception& ex) {
            why = ex.what();
        } catch (...) {
        }
        m_rsx->raiseHang("a display-list job failed");
        return Error{"a display-list job failed", "SPU job", why, ExitCode::kGpuFault};
    }
    if (afterError) {
        std::string why = "unknown exception";
        try {
            std::rethrow_exception(afterError);
        } catch (const std::exception& ex) {
            why = ex.what();
        } catch (...) {
        }
        m_rsx->raiseHang("an SPU job of the frame's handoff failed: " + why);
        (void)m_rsx->waitIdle(std::chrono::milliseconds(m_cfg.watchdogMs));
        if (const std::optional<Error> listError = work.error()) {  // a failed list left the handoff nothing to wait for: the list is the cause
            Error e = *listError;
            if (e.code == ExitCode::kOk || e.code == ExitCode::kBadInput) e.code = ExitCode::kCheckFailed;
            return e;
        }
        return Error{"an SPU job of the frame failed", "SPU job", why, ExitCode::kGpuFault};
    }
    const gpu::WaitResult wr = m_rsx->waitIdle(std::chrono::milliseconds(m_cfg.watchdogMs));
    if (wr == gpu::WaitResult::kTimeout) m_rsx->raiseHang("the frame did not finish within the watchdog");
    if (auto e = faultError()) return *e;
    if (const std::optional<Error> listError = work.error()) {
        Error e = *listError;
        if (e.code == ExitCode::kOk || e.code == ExitCode::kBadInput) e.code = ExitCode::kCheckFailed;
        return e;
    }
    const gpu::RsxCounters c1 = m_rsx->counters();
    const alloc::AllocatorStats a1 = m_alloc->stats();
    st.commandBytes = work.words.load() * 4;
    st.dataBytes = work.dataWords.load() * 4;
    st.chunks = work.chunks.load();
    st.blocksUsed = m_fanOut.takeBlocksUsed();
    st.starvationNs = c1.starvationNs - c0.starvationNs;
    st.stallNs = a1.stallNs - a0.stallNs;
    st.ppuWaitNs = waited;
    st.seconds = static_cast<double>(nowNs() - t0) / 1e9;
    return st;
}

ChainedResult DisplayRunner::Impl::runChained(uint64_t frames, double seconds, const FrameSource& source) {
    ChainedResult r;
    std::array<std::unique_ptr<FrameWork>, 4> inFlight;
    const uint64_t t0 = nowNs();
    const uint64_t deadline = t0 + static_cast<uint64_t>(seconds * 1e9);
    uint32_t prevNextSlot = ~0u;
    uint64_t latencySum = 0, lastStall = 0, ppuWaitNs = 0;
    uint64_t frame = 0;
    auto noteFailure = [&](const Error& e) {
        ++r.listFailures;
        if (r.firstListFailure.empty()) r.firstListFailure = e.message();
    };
    auto collect = [&](FrameWork& w) {
        w.done.wait();
        r.listFailures += w.failures.load();
        if (const std::optional<Error> listError = w.error(); listError && r.firstListFailure.empty())
            r.firstListFailure = listError->message();
    };
    const uint64_t firstFrame = m_frames;
    for (;; ++frame) {
        const uint64_t now = nowNs();
        if (frames ? frame >= frames : (frame > 0 && now >= deadline)) break;
        if (faulted()) break;
        const uint64_t f = m_frames;
        uint64_t waited = 0;
        if (frame >= 2) {
            // The main list's half is free once the RSX started frame f − 1 (it left this half).
            if (!waitUntil([&] { return uint64_t{m_labels->load(labels::kFrameStart)} >= f; }, waited)) {
                noteFailure(Error{"the RSX did not start frame " + std::to_string(f - 1), "PPU", "waited past the watchdog", ExitCode::kGpuFault});
                break;
            }
        }
        if (auto& old = inFlight[f % 4]) {
            collect(*old);
            old.reset();
        }
        const uint64_t rsxFrame = m_labels->load(labels::kFrameStart);  // frame + 1 of the frame the RSX is in
        const uint64_t latency = f + 1 - std::min<uint64_t>(rsxFrame, f + 1);
        latencySum += latency;
        r.maxFrameLatency = std::max(r.maxFrameLatency, latency);
        if (r.memorySamples.size() < 4096) r.memorySamples.push_back(m_alloc->bytesInUse());
        {
            const alloc::AllocatorStats s = m_alloc->stats();
            // The runner's own waits (main-list half, window) are CPU stall too.
            const uint64_t total = s.stallNs + s.frameWaitNs + ppuWaitNs;
            r.maxFrameStallNs = std::max(r.maxFrameStallNs, total - lastStall);
            lastStall = total;
        }
        if (Status s = m_alloc->beginFrame(f); !s) {
            noteFailure(s.error());
            break;
        }
        auto work = std::make_unique<FrameWork>();
        work->frame = f;
        work->owned = source(frame);
        work->jobs = &work->owned;
        work->firstSequence = m_sequence;
        m_sequence += work->owned.size();
        auto next = writeMainList(*work, true);
        if (!next) {
            for (size_t i = 0; i < work->owned.size(); ++i) m_alloc->listFinished(work->firstSequence + i);
            noteFailure(next.error());
            break;
        }
        const uint32_t base = kMainIo + static_cast<uint32_t>(f % 2) * kHalfBytes;
        if (prevNextSlot == ~0u) {
            m_rsx->setGetPut(base, kEndIo);
        } else {
            std::atomic_ref<uint32_t>(*host(prevNextSlot)).store(cmdbuf::oldJumpWord(base), std::memory_order_release);
        }
        prevNextSlot = *next;
        ++m_frames;
        const bool ok = submitJobs(*work, waited);
        ppuWaitNs += waited;
        inFlight[f % 4] = std::move(work);
        if (!ok) break;
    }
    // End: the last frame's next-frame slot jumps to put, and the RSX goes idle.
    if (prevNextSlot != ~0u)
        std::atomic_ref<uint32_t>(*host(prevNextSlot)).store(cmdbuf::oldJumpWord(kEndIo), std::memory_order_release);
    for (auto& w : inFlight)
        if (w) collect(*w);
    const gpu::WaitResult wr = m_rsx->waitIdle(std::chrono::milliseconds(m_cfg.watchdogMs));
    if (wr == gpu::WaitResult::kTimeout) m_rsx->raiseHang("the run's RSX did not go idle");
    // The next run (if any) starts over at the top of the main memory.
    m_rsx->setGetPut(kMainIo, kMainIo);
    const uint64_t t1 = nowNs();
    r.frames = m_frames - firstFrame;
    r.seconds = static_cast<double>(t1 - t0) / 1e9;
    r.alloc = m_alloc->stats();
    r.alloc.frameWaitNs += ppuWaitNs;
    if (auto e = faultError()) {
        r.faults = 1;
        r.faultMessage = e->message();
    }
    r.starvationNs = m_rsx->counters().starvationNs;
    r.rsxBusyNs = t1 - t0;
    r.meanFrameLatency = frame ? static_cast<double>(latencySum) / static_cast<double>(frame) : 0;
    return r;
}

DisplayRunner::DisplayRunner(const RunnerConfig& config) : m_impl(std::make_unique<Impl>(config)) {}
DisplayRunner::~DisplayRunner() = default;
gpu::Rsx& DisplayRunner::rsx() { return *m_impl->m_rsx; }
const alloc::CommandAllocator& DisplayRunner::allocator() const { return *m_impl->m_alloc; }
const RunnerConfig& DisplayRunner::config() const { return m_impl->m_cfg; }
Result<FrameListStats> DisplayRunner::runFrame(const std::vector<ListJob>& jobs, std::span<const jobs::JobDesc> afterLists) {
    return m_impl->runFrame(jobs, afterLists);
}
ChainedResult DisplayRunner::runChained(uint64_t frames, double seconds, const FrameSource& source) {
    return m_impl->runChained(frames, seconds, source);
}
size_t DisplayRunner::peakCommandMemory() const { return m_impl->m_alloc->stats().peakBytes; }
uint64_t DisplayRunner::streamHash() const { return m_impl->m_observer->hash(); }
uint64_t DisplayRunner::streamCommands() const { return m_impl->m_observer->commands(); }

ReuseReport DisplayRunner::reuseReport() const {
    ReuseReport r;
    const alloc::ReuseChecker* c = m_impl->m_checker.get();
    if (!c) return r;
    r.enabled = true;
    r.claimsChecked = c->claims();
    r.readsChecked = c->readsChecked();
    r.chunksRead = c->blocksRead();
    r.violations = c->violationCount();
    r.first = c->violations();
    return r;
}

}  // namespace cf::display
