#include "app/frame_driver.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <memory>
#include <mutex>
#include <thread>

#include "cmdbuf/args.h"
#include "cmdbuf/decoder.h"
#include "common/check.h"
#include "gpu_emu/rsx.h"
#include "jobs/spu_pool.h"
#include "renderer/rsx_fence_labels.h"

namespace cf::app {

namespace {

using namespace std::chrono_literals;
namespace args = cmdbuf::args;

// IO layout: main lists in the first MiB, the allocator's memory from the second.
constexpr uint32_t kMainIo = 0;
constexpr uint32_t kMainBytes = 1u << 20;
constexpr uint32_t kMainHalfWords = (256u << 10) / 4;   // M0 at 0, M1 at 256 KiB
constexpr uint32_t kPutIo = kMainBytes - 16;            // never reached until the run ends
constexpr uint32_t kAllocIo = 1u << 20;
// Labels (user labels 64–255): frame start and slots consumed are command labels the PPU uses
// to throttle; 70 is the ring's and double buffer's frame fence; blocks from 72.
constexpr uint32_t kFrameStartLabel = 64;
constexpr uint32_t kSlotLabel = 65;
constexpr uint32_t kSlotWords = 9;  // slot, 4 epilogue words, SEMAPHORE_OFFSET + RELEASE

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

uint64_t mix(uint64_t x) {  // splitmix64
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

struct Rng {
    uint64_t s;
    uint64_t next() { return s = mix(s); }
    uint32_t below(uint32_t n) { return n ? static_cast<uint32_t>(next() % n) : 0; }
};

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

class DriverObserver final : public gpu::RsxObserver {
public:
    DriverObserver(const FrameRunConfig& c, alloc::ReuseChecker* checker)
        : m_cfg(c), m_checker(checker), m_rng{mix(c.timingSeed ^ 0x5253580000000000ull)} {}
    void attach(gpu::Rsx* rsx) { m_rsx = rsx; }

    void onFetch(uint32_t io, uint32_t bytes) override {
        // A slow RSX: the delay comes before the checker hears of the batch, so the block the
        // front end is in stays "being read" meanwhile — the window a too-early free would hit.
        if (m_cfg.maxRsxDelayUs && m_rng.below(std::max(1u, m_cfg.rsxDelayEvery)) == 0)
            spinFor(uint64_t{m_rng.below(m_cfg.maxRsxDelayUs + 1)} * 1000);
        if (m_cfg.paceRsx && m_rsx) pace();
        if (m_checker) m_checker->onFetch(io);
        if (m_cfg.hashStream && m_rsx) hashBatch(io, bytes);
    }

    uint64_t hash() const { return m_visitor.hash; }
    uint64_t commands() const { return m_visitor.commands; }

private:
    // The modelled-GPU mode at the model's speed: a batch may start only once the wall time since
    // the previous one covers the model time charged since (the previous batch's words and back-end
    // work). Starvation charges no cycles, so an RSX that waited builds no credit to burst with.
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

    const FrameRunConfig& m_cfg;
    alloc::ReuseChecker* m_checker;
    gpu::Rsx* m_rsx = nullptr;
    Rng m_rng;
    HashVisitor m_visitor;
    std::vector<uint32_t> m_words;
    uint64_t m_paceWallNs = 0, m_paceModelNs = 0;
};

class Driver {
public:
    explicit Driver(const FrameRunConfig& c) : m_cfg(c) {
        CHECK(c.spus >= 1 && c.spus <= jobs::kMaxSpus);
        CHECK(c.jobsPerFrame >= 1 && c.jobsPerFrame * kSlotWords + 16 < kMainHalfWords);
        CHECK(c.minGroups >= 1 && c.minGroups <= c.maxGroups);
        m_allocCfg = c.alloc;
        m_allocCfg.ioBase = kAllocIo;
        m_allocCfg.watchdog = std::chrono::milliseconds(c.watchdogMs);
        if (c.checker) {
            CHECK(c.alloc.kind == alloc::StrategyKind::kFencedBlocks);
            m_checker = std::make_unique<alloc::ReuseChecker>(kAllocIo, c.alloc.blockBytes, c.alloc.blockCount);
            m_allocCfg.listener = m_checker.get();
        }
        m_observer = std::make_unique<DriverObserver>(c, m_checker.get());
        gpu::RsxConfig rc;
        rc.watchdog = std::chrono::milliseconds(c.watchdogMs);
        rc.observer = m_observer.get();
        rc.localMemoryBytes = size_t{1} << 20;
        rc.name = "RSX";
        m_rsx = std::make_unique<gpu::Rsx>(rc);
        m_observer->attach(m_rsx.get());
        m_labels = std::make_unique<render::RsxFenceLabels>(m_rsx->memory());
        m_alloc = alloc::CommandAllocator::create(m_allocCfg, *m_labels);
        m_main.reset(static_cast<uint32_t*>(std::aligned_alloc(4096, kMainBytes)));
        std::fill_n(m_main.get(), kMainBytes / 4, 0u);
        CHECK(m_rsx->memory().mapMainMemory(kMainIo, m_main.get(), kMainBytes).ok());
        CHECK(m_rsx->memory().mapMainMemory(kAllocIo, m_alloc->regionHost(), m_alloc->regionBytes()).ok());
        // Worst case blocks per sub-list: every group at most 39 words, plus the chaining words.
        const uint32_t listWords = c.maxGroups * 39 + 16;
        const uint32_t usable = c.alloc.blockBytes / 4 - 1 - 2 * alloc::CommandAllocator::kSyncWords - 39;
        m_maxBlocksPerList = listWords / std::max(1u, usable) + 2;
        m_window = c.window;
        if (m_window == 0)
            m_window = c.alloc.kind == alloc::StrategyKind::kFencedBlocks ? std::max(1u, c.alloc.blockCount / m_maxBlocksPerList)
                                                                          : 2 * c.jobsPerFrame;
    }

    FrameRunResult run();
    void runJob(uint64_t seq, int spu);

private:
    uint32_t* mainHost(uint32_t io) { return m_main.get() + io / 4; }
    uint32_t label(uint32_t i) const { return m_labels->load(i); }
    bool faulted() const { return m_rsx->fault().has_value(); }
    // Waits (PPU) until `ready`; false when the RSX faulted or the watchdog passed.
    template <typename F>
    bool waitUntil(F ready, uint64_t& waitedNs) {
        const uint64_t t0 = nowNs();
        uint32_t n = 0;
        while (!ready()) {
            if (faulted() || m_abort.load()) return false;
            if (nowNs() - t0 > uint64_t{m_cfg.watchdogMs} * 4'000'000) return false;
            if (++n < 64) std::this_thread::yield();
            else std::this_thread::sleep_for(20us);
        }
        waitedNs += nowNs() - t0;
        return true;
    }
    void writeSubList(alloc::SubListWriter& w, Rng& rng, uint32_t slot, Status& status);

    const FrameRunConfig& m_cfg;
    alloc::AllocatorConfig m_allocCfg;
    std::unique_ptr<alloc::ReuseChecker> m_checker;
    std::unique_ptr<DriverObserver> m_observer;
    std::unique_ptr<gpu::Rsx> m_rsx;
    std::unique_ptr<render::RsxFenceLabels> m_labels;
    std::unique_ptr<alloc::CommandAllocator> m_alloc;
    struct FreeDeleter {
        void operator()(uint32_t* p) const { std::free(p); }
    };
    std::unique_ptr<uint32_t, FreeDeleter> m_main;
    uint32_t m_maxBlocksPerList = 1;
    uint32_t m_window = 1;
    std::vector<uint32_t> m_slotIo;  // per job sequence % ring: IO of its slot
    std::atomic<bool> m_abort{false};
    uint64_t m_ppuWaitNs = 0;
    std::atomic<uint64_t> m_listFailures{0};
    std::mutex m_failMutex;
    std::string m_firstFailure;
};

void Driver::writeSubList(alloc::SubListWriter& w, Rng& rng, uint32_t slot, Status& status) {
    // The frame's content: a pure function of (seed, frame, slot). Transform constants (per-frame
    // GPU data carried in the command buffer, as on the RSX) and depth-bounds state.
    const uint32_t groups = m_cfg.minGroups + rng.below(m_cfg.maxGroups - m_cfg.minGroups + 1);
    uint32_t values[32];
    for (uint32_t g = 0; g < groups && status.ok(); ++g) {
        if (rng.below(4) != 0) {
            const uint32_t n = 1 + rng.below(32);
            for (uint32_t i = 0; i < n; ++i) values[i] = std::bit_cast<uint32_t>(static_cast<float>(rng.below(1 << 20)) / 1024.0f);
            status = w.ensure(2 + static_cast<uint32_t>(cmdbuf::CommandWriter::wordsForData(n)));
            if (!status) return;
            CHECK(w.writer().put(args::NV4097_SET_TRANSFORM_CONSTANT_LOAD{(slot * 8 + g) % 400}));
            CHECK(w.writer().putArray(cmdbuf::Method::NV4097_SET_TRANSFORM_CONSTANT, 0, std::span<const uint32_t>(values, n)));
        } else {
            status = w.ensure(4);
            if (!status) return;
            const float lo = static_cast<float>(rng.below(1000)) / 1000.0f;
            CHECK(w.writer().put(args::NV4097_SET_DEPTH_BOUNDS_MIN{lo}));
            CHECK(w.writer().put(args::NV4097_SET_DEPTH_BOUNDS_MAX{std::min(1.0f, lo + 0.25f)}));
        }
    }
}

void Driver::runJob(uint64_t seq, int spu) {
    const uint64_t frame = seq / m_cfg.jobsPerFrame;
    const uint32_t slot = static_cast<uint32_t>(seq % m_cfg.jobsPerFrame);
    const uint32_t slotIo = m_slotIo[seq % m_slotIo.size()];
    if (m_cfg.maxJobDelayUs) {
        Rng t{mix(m_cfg.timingSeed * 0x100000001B3ull ^ seq)};
        spinFor(uint64_t{t.below(m_cfg.maxJobDelayUs + 1)} * 1000);
    }
    Rng rng{mix(m_cfg.seed ^ mix(seq + 1))};
    alloc::WriterId id{frame, slot, seq, slot + 1 == m_cfg.jobsPerFrame, spu};
    alloc::SubListWriter w(*m_alloc, id);
    Status status = m_abort.load() ? Status(Error{"run aborted", "", "", ExitCode::kCheckFailed}) : w.begin();
    if (status) writeSubList(w, rng, slot, status);
    if (status) status = w.finish();
    uint32_t tail[alloc::CommandAllocator::kSyncWords] = {};
    uint32_t slotWord = 0;  // a NOP: a list that got no memory is left out, the RSX moves on
    if (status) {
        cmdbuf::CommandWriter tw(tail, slotIo + 4);
        m_alloc->writeListEpilogue(tw, w.lastChunk());
        slotWord = cmdbuf::callWord(w.startOffset());
    } else {
        m_listFailures.fetch_add(1);
        std::lock_guard lk(m_failMutex);
        if (m_firstFailure.empty()) m_firstFailure = status.error().message();
    }
    // The epilogue words first, then the slot with a release store: the RSX's acquire load of the
    // slot sees the complete sub-list and the fence after it.
    alloc::CommandAllocator::publish(mainHost(slotIo + 4), tail);
    std::atomic_ref<uint32_t>(*mainHost(slotIo)).store(slotWord, std::memory_order_release);
}

FrameRunResult Driver::run() {
    FrameRunResult r;
    m_alloc->initLabels();
    m_labels->store(kFrameStartLabel, 0);
    m_labels->store(kSlotLabel, 0);
    m_slotIo.assign(size_t{m_cfg.jobsPerFrame} * 4, 0);
    m_rsx->setGetPut(kMainIo, kMainIo);

    jobs::PoolOptions po;
    po.spus = m_cfg.spus;
    po.defaultMode = jobs::ExecMode::kDirect;
    jobs::SpuPool pool(po);
    std::vector<std::unique_ptr<jobs::DependencyCounter>> frameDone;
    for (int i = 0; i < 4; ++i) frameDone.push_back(std::make_unique<jobs::DependencyCounter>());

    const uint64_t t0 = nowNs();
    const uint64_t deadline = t0 + static_cast<uint64_t>(m_cfg.seconds * 1e9);
    uint32_t prevNextSlot = 0;
    uint64_t latencySum = 0;
    uint64_t lastStall = 0;
    uint64_t frame = 0;
    std::vector<uint32_t> staging(kMainHalfWords);
    for (;; ++frame) {
        const uint64_t now = nowNs();
        if (m_cfg.frames ? frame >= m_cfg.frames : (frame > 0 && now >= deadline)) break;
        if (faulted() || m_abort.load()) break;
        uint64_t waited = 0;
        if (frame >= 2) {
            // The main list's buffer is free once the RSX started frame − 1 (it left this buffer).
            if (!waitUntil([&] { return label(kFrameStartLabel) >= frame; }, waited)) break;
            frameDone[(frame - 2) % 4]->wait();
            frameDone[(frame - 2) % 4]->reset();
        }
        const uint64_t rsxFrame = label(kFrameStartLabel);  // frame + 1 of the frame the RSX is in
        const uint64_t latency = frame + 1 - std::min<uint64_t>(rsxFrame, frame + 1);
        latencySum += latency;
        r.maxFrameLatency = std::max(r.maxFrameLatency, latency);
        if (r.memorySamples.size() < 4096) r.memorySamples.push_back(m_alloc->bytesInUse());
        {
            const alloc::AllocatorStats s = m_alloc->stats();
            // The driver's own waits (main-list buffer, sub-list window) are CPU stall too: the
            // window is what a small block pool costs the PPU.
            const uint64_t total = s.stallNs + s.frameWaitNs + m_ppuWaitNs;
            r.maxFrameStallNs = std::max(r.maxFrameStallNs, total - lastStall);
            lastStall = total;
        }
        if (Status s = m_alloc->beginFrame(frame); !s) {
            m_listFailures.fetch_add(1);
            std::lock_guard lk(m_failMutex);
            if (m_firstFailure.empty()) m_firstFailure = s.error().message();
            break;
        }

        const uint32_t base = kMainIo + static_cast<uint32_t>(frame % 2) * kMainHalfWords * 4;
        cmdbuf::CommandWriter w(std::span<uint32_t>(staging), base);
        CHECK(w.put(args::NV406E_SEMAPHORE_OFFSET{kFrameStartLabel * alloc::kLabelStride}));
        CHECK(w.put(args::NV406E_SEMAPHORE_RELEASE{static_cast<uint32_t>(frame + 1)}));
        for (uint32_t s = 0; s < m_cfg.jobsPerFrame; ++s) {
            const uint64_t seq = frame * m_cfg.jobsPerFrame + s;
            m_slotIo[seq % m_slotIo.size()] = w.jumpToSelf();
            CHECK(w.nop(alloc::CommandAllocator::kSyncWords));
            CHECK(w.put(args::NV406E_SEMAPHORE_OFFSET{kSlotLabel * alloc::kLabelStride}));
            CHECK(w.put(args::NV406E_SEMAPHORE_RELEASE{static_cast<uint32_t>(seq + 1)}));
        }
        m_alloc->writeFrameEnd(w, frame);
        const uint32_t nextSlot = w.jumpToSelf();
        CHECK_NE(nextSlot, ~0u);
        alloc::CommandAllocator::publish(mainHost(base), w.written());
        if (frame == 0) m_rsx->setPut(kPutIo);
        else std::atomic_ref<uint32_t>(*mainHost(prevNextSlot)).store(cmdbuf::oldJumpWord(base), std::memory_order_release);
        prevNextSlot = nextSlot;

        jobs::DependencyCounter& done = *frameDone[frame % 4];
        for (uint32_t s = 0; s < m_cfg.jobsPerFrame; ++s) {
            const uint64_t seq = frame * m_cfg.jobsPerFrame + s;
            // At most `window` sub-lists written but not yet consumed: enough memory for all of
            // them, so a writer never waits for memory held by lists behind an unpatched slot.
            if (seq >= m_window && !waitUntil([&] { return label(kSlotLabel) + uint64_t{m_window} > seq; }, waited)) {
                m_abort.store(true);
            }
            Driver* self = this;
            jobs::JobDesc job;
            job.name = "display list";
            job.entry = [self, seq](jobs::JobContext& ctx) { self->runJob(seq, ctx.spu()); };
            pool.submit(std::move(job), {.signal = &done});
        }
        m_ppuWaitNs += waited;
    }
    // End: the last frame's next-frame slot jumps to put, and the RSX goes idle.
    if (frame > 0)
        std::atomic_ref<uint32_t>(*mainHost(prevNextSlot)).store(cmdbuf::oldJumpWord(kPutIo), std::memory_order_release);
    pool.shutdown();
    const gpu::WaitResult wr = m_rsx->waitIdle(std::chrono::milliseconds(m_cfg.watchdogMs * 4));
    if (wr == gpu::WaitResult::kTimeout) m_rsx->raiseHang("the run's RSX did not go idle");
    const uint64_t t1 = nowNs();

    r.frames = frame;
    r.seconds = static_cast<double>(t1 - t0) / 1e9;
    r.alloc = m_alloc->stats();
    r.alloc.frameWaitNs += m_ppuWaitNs;
    if (m_checker) {
        r.violations = m_checker->violationCount();
        r.firstViolations = m_checker->violations();
        r.blocksRead = m_checker->blocksRead();
    }
    if (auto f = m_rsx->fault()) {
        r.faults = 1;
        r.faultMessage = std::string(gpu::faultKindName(f->kind)) + " at get=0x" + [&] {
            char b[16];
            std::snprintf(b, sizeof b, "%x", f->get);
            return std::string(b);
        }() + ": " + f->message;
    }
    r.listFailures = m_listFailures.load();
    r.firstListFailure = m_firstFailure;
    const gpu::RsxCounters c = m_rsx->counters();
    r.starvationNs = c.starvationNs;
    r.rsxBusyNs = t1 - t0;
    r.meanFrameLatency = frame ? static_cast<double>(latencySum) / static_cast<double>(frame) : 0;
    r.streamHash = m_observer->hash();
    r.streamCommands = m_observer->commands();
    return r;
}

}  // namespace

FrameRunResult runFrames(const FrameRunConfig& config) {
    Driver d(config);
    return d.run();
}

}  // namespace cf::app
