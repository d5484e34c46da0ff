#include "display_lists.h"

#include <atomic>
#include <bitset>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "cmdbuf/args.h"
#include "common/check.h"
#include "jobs/spu_pool.h"
#include "renderer/rsx_fence_labels.h"

namespace cf::render {

namespace {

namespace args = cmdbuf::args;

// IO layout: the main list in the first MiB, the allocator's memory from the second.
constexpr uint32_t kMainIo = 0;
constexpr uint32_t kMainBytes = 1u << 20;
constexpr uint32_t kAllocIo = 1u << 20;
// Labels: 64 = the frame the RSX started (a command label), 70 = the ring's and double buffer's
// frame fence, 72 … = one per fenced block.
constexpr uint32_t kFrameStartLabel = 64;
constexpr uint32_t kSlotLabel = 65;  // the sub-lists the RSX has finished (a command label after each slot)
constexpr uint32_t kFrameFenceLabel = 70;
constexpr uint32_t kFirstBlockLabel = 72;

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

// Which blocks a frame claimed (the stats' blocks_used).
class BlockTally final : public alloc::ClaimListener {
public:
    void onClaim(uint32_t block, const alloc::ClaimInfo&) override {
        if (block < m_used.size()) m_used[block].store(true, std::memory_order_relaxed);
    }
    uint64_t takeCount() {
        uint64_t n = 0;
        for (auto& b : m_used) n += b.exchange(false, std::memory_order_relaxed);
        return n;
    }

private:
    std::array<std::atomic<bool>, alloc::kLabelCount> m_used{};
};

}  // namespace

class DisplayListRunner::Impl {
public:
    explicit Impl(const DisplayListConfig& c) : m_cfg(c) {
        CHECK(c.spus >= 1 && c.spus <= jobs::kMaxSpus);
        gpu::RsxConfig rc;
        rc.localMemoryBytes = c.localMemoryBytes;
        rc.watchdog = std::chrono::milliseconds(c.watchdogMs);
        rc.programs = c.programs;
        rc.rasterThreads = c.rasterThreads;
        rc.observer = c.observer;
        rc.trace = c.trace;
        m_rsx = std::make_unique<gpu::Rsx>(rc);
        m_labels = std::make_unique<RsxFenceLabels>(m_rsx->memory());

        alloc::AllocatorConfig ac;
        ac.kind = c.allocator;
        ac.blockBytes = c.blockBytes;
        ac.blockCount = c.blockCount;
        ac.firstLabel = kFirstBlockLabel;
        ac.frameLabel = kFrameFenceLabel;
        ac.ioBase = kAllocIo;
        ac.watchdog = std::chrono::milliseconds(c.watchdogMs);
        ac.listener = &m_tally;
        // Ring and double buffer: at least 8 MiB (the double buffer splits it in two halves); the
        // frame's lists take a few hundred KiB.
        ac.regionBytes = std::max(size_t{c.blockBytes} * c.blockCount, size_t{8} << 20);
        m_alloc = alloc::CommandAllocator::create(ac, *m_labels);
        m_main.reset(static_cast<uint32_t*>(std::aligned_alloc(4096, kMainBytes)));
        std::fill_n(m_main.get(), kMainBytes / 4, 0u);
        CHECK(m_rsx->memory().mapMainMemory(kMainIo, m_main.get(), kMainBytes).ok());
        CHECK(m_rsx->memory().mapMainMemory(kAllocIo, m_alloc->regionHost(), m_alloc->regionBytes()).ok());
        m_alloc->initLabels();
        m_labels->store(kFrameStartLabel, 0);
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

    Result<ListFrameStats> runFrame(uint64_t frame, const std::vector<ListJob>& jobs);

    DisplayListConfig m_cfg;
    std::unique_ptr<gpu::Rsx> m_rsx;
    std::unique_ptr<RsxFenceLabels> m_labels;
    BlockTally m_tally;
    std::unique_ptr<alloc::CommandAllocator> m_alloc;
    struct FreeDeleter {
        void operator()(uint32_t* p) const { std::free(p); }
    };
    std::unique_ptr<uint32_t, FreeDeleter> m_main;
    std::unique_ptr<jobs::SpuPool> m_pool;
    uint64_t m_frames = 0;    // frames run so far
    uint64_t m_sequence = 0;  // sub-lists written so far (the ring's slot order)
};

Result<ListFrameStats> DisplayListRunner::Impl::runFrame(uint64_t, const std::vector<ListJob>& jobs) {
    // The allocator and the main list count the frames this runner ran (the ring takes writers in
    // slot order over the whole run, the double buffer waits for the frame before last).
    const uint64_t frame = m_frames++;
    ListFrameStats st;
    const uint64_t t0 = nowNs();
    const gpu::RsxCounters c0 = m_rsx->counters();
    const alloc::AllocatorStats a0 = m_alloc->stats();
    if (Status s = m_alloc->beginFrame(frame); !s) return s.error();

    // The main list. The RSX is idle at the end of the previous frame's list; each frame's list
    // starts over at the top of the main memory (everything before it was consumed).
    m_rsx->setGetPut(kMainIo, kMainIo);
    const uint32_t slotWords = 1 + alloc::CommandAllocator::kSyncWords + 4;
    const size_t listWords = 2 + jobs.size() * slotWords + 2 * alloc::CommandAllocator::kSyncWords + 4;
    if (listWords * 4 > kMainBytes) return Error{"too many display-list jobs", "main list", std::to_string(jobs.size()) + " slots do not fit in 1 MiB"};
    std::vector<uint32_t> staging(listWords, 0);
    cmdbuf::CommandWriter w(std::span<uint32_t>(staging), kMainIo);
    CHECK(w.put(args::NV406E_SEMAPHORE_OFFSET{kFrameStartLabel * alloc::kLabelStride}));
    CHECK(w.put(args::NV406E_SEMAPHORE_RELEASE{static_cast<uint32_t>(frame + 1)}));
    std::vector<uint32_t> slotIo(jobs.size());
    for (size_t i = 0; i < jobs.size(); ++i) {
        slotIo[i] = w.jumpToSelf();
        CHECK(w.nop(alloc::CommandAllocator::kSyncWords));  // the list epilogue goes here
        CHECK(w.put(args::NV406E_SEMAPHORE_OFFSET{kSlotLabel * alloc::kLabelStride}));
        CHECK(w.put(args::NV406E_SEMAPHORE_RELEASE{static_cast<uint32_t>(m_sequence + i + 1)}));
    }
    m_alloc->writeFrameEnd(w, frame);
    const uint32_t put = w.offset();
    CHECK(!w.overflowed());
    alloc::CommandAllocator::publish(m_main.get() + kMainIo / 4, w.written());
    st.commandBytes += w.size() * 4;
    m_rsx->setPut(put);  // the RSX starts now and spins on the first slot until its job is done

    // The jobs, out of order on the SPUs. A job's entry captures only a pointer and its index.
    struct Shared {
        Impl* self;
        uint64_t frame;
        uint64_t firstSequence;
        const std::vector<ListJob>* jobs;
        const std::vector<uint32_t>* slotIo;
        std::atomic<uint64_t> words{0}, dataWords{0}, chunks{0};
        std::mutex errorMutex;
        std::optional<Error> firstError;
        void run(size_t i, int spu) {
            const ListJob& job = (*jobs)[i];
            const uint32_t slot = (*slotIo)[i];
            alloc::WriterId id{frame, static_cast<uint32_t>(i), firstSequence + i, i + 1 == jobs->size(), spu};
            alloc::SubListWriter sw(*self->m_alloc, id);
            Status s = sw.begin();
            if (s) s = job.write(sw, spu);
            if (s) s = sw.finish();
            uint32_t tail[alloc::CommandAllocator::kSyncWords] = {};
            uint32_t slotWord = 0;  // a list that failed becomes a NOP: the RSX moves on
            if (s) {
                cmdbuf::CommandWriter tw(tail, slot + 4);
                self->m_alloc->writeListEpilogue(tw, sw.lastChunk());
                slotWord = cmdbuf::callWord(sw.startOffset());
                words.fetch_add(sw.wordsWritten(), std::memory_order_relaxed);
                dataWords.fetch_add(sw.dataWords(), std::memory_order_relaxed);
                chunks.fetch_add(sw.chunks(), std::memory_order_relaxed);
            } else {
                std::lock_guard lk(errorMutex);
                if (!firstError) {
                    Error e = s.error();
                    e.where = job.name + (e.where.empty() ? "" : ": " + e.where);
                    firstError = e;
                }
            }
            // The epilogue first, then the slot with a release store: the RSX's acquire load of
            // the slot sees the complete sub-list and the fence after it.
            uint32_t* main = self->m_main.get();
            alloc::CommandAllocator::publish(main + (slot + 4) / 4, tail);
            std::atomic_ref<uint32_t>(main[slot / 4]).store(slotWord, std::memory_order_release);
        }
    } shared;
    shared.self = this;
    shared.frame = frame;
    shared.firstSequence = m_sequence;
    m_sequence += jobs.size();
    shared.jobs = &jobs;
    shared.slotIo = &slotIo;
    jobs::DependencyCounter done;
    // At most `window` sub-lists written and not yet consumed: a job must never wait for a block
    // held by lists behind a slot whose job has not run (the RSX frees blocks in slot order only).
    const uint64_t window = std::max<uint64_t>(1, m_cfg.blockCount / 8);
    uint64_t waitedNs = 0;
    for (size_t i = 0; i < jobs.size(); ++i) {
        const uint64_t seq = shared.firstSequence + i;
        if (i >= window) {
            const uint64_t w0 = nowNs();
            uint32_t spins = 0;
            while (m_labels->load(kSlotLabel) + window <= seq) {
                if (m_rsx->fault() || nowNs() - w0 > uint64_t{m_cfg.watchdogMs} * 1'000'000) break;
                if (++spins < 64) std::this_thread::yield();
                else std::this_thread::sleep_for(std::chrono::microseconds(20));
            }
            waitedNs += nowNs() - w0;
        }
        jobs::JobDesc jd;
        jd.name = jobs[i].name;
        Shared* sh = &shared;
        jd.entry = [sh, i](jobs::JobContext& ctx) { sh->run(i, ctx.spu()); };
        m_pool->submit(std::move(jd), {.signal = &done});
    }
    if (std::exception_ptr e = done.waitNoThrow()) {
        done.reset();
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
    const gpu::WaitResult wr = m_rsx->waitIdle(std::chrono::milliseconds(m_cfg.watchdogMs));
    if (wr == gpu::WaitResult::kTimeout) m_rsx->raiseHang("the frame did not finish within the watchdog");
    if (auto f = m_rsx->fault()) {
        char where[64];
        std::snprintf(where, sizeof where, "get=0x%08x word=0x%08x", f->get, f->word);
        return Error{std::string("the RSX faulted (") + gpu::faultKindName(f->kind) + ")", where, f->message, ExitCode::kGpuFault};
    }
    if (shared.firstError) {
        Error e = *shared.firstError;
        e.code = ExitCode::kCheckFailed;
        return e;
    }
    const gpu::RsxCounters c1 = m_rsx->counters();
    const alloc::AllocatorStats a1 = m_alloc->stats();
    st.commandBytes += shared.words.load() * 4;
    st.dataBytes = shared.dataWords.load() * 4;
    st.chunks = shared.chunks.load();
    st.blocksUsed = m_tally.takeCount();
    st.starvationNs = c1.starvationNs - c0.starvationNs;
    st.stallNs = a1.stallNs - a0.stallNs;
    st.ppuWaitNs = waitedNs;
    st.seconds = static_cast<double>(nowNs() - t0) / 1e9;
    return st;
}

DisplayListRunner::DisplayListRunner(const DisplayListConfig& config) : m_impl(std::make_unique<Impl>(config)) {}
DisplayListRunner::~DisplayListRunner() = default;
gpu::Rsx& DisplayListRunner::rsx() { return *m_impl->m_rsx; }
const alloc::CommandAllocator& DisplayListRunner::allocator() const { return *m_impl->m_alloc; }
int DisplayListRunner::spus() const { return m_impl->m_cfg.spus; }
Result<ListFrameStats> DisplayListRunner::runFrame(uint64_t frame, const std::vector<ListJob>& jobs) {
    return m_impl->runFrame(frame, jobs);
}
size_t DisplayListRunner::peakCommandMemory() const { return m_impl->m_alloc->stats().peakBytes; }

}  // namespace cf::render
