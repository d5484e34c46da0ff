#include "gpu_emu/rsx.h"

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "backoff.h"
#include "blit.h"
#include "draw_state.h"
#include "rasterizer.h"
#include "cmdbuf/args.h"
#include "cmdbuf/decoder.h"
#include "cmdbuf/method.h"
#include "timing_model.h"

namespace cf::gpu {

using cmdbuf::Method;
namespace g = cmdbuf::gcm;
namespace args = cmdbuf::args;

const char* faultKindName(FaultKind k) {
    switch (k) {
        case FaultKind::kInvalidCommand: return "invalid_command";
        case FaultKind::kUnknownMethod: return "unknown_method";
        case FaultKind::kBadAddress: return "bad_address";
        case FaultKind::kBadJumpTarget: return "bad_jump_target";
        case FaultKind::kNestedCall: return "nested_call";
        case FaultKind::kReturnWithoutCall: return "return_without_call";
        case FaultKind::kMisalignedLabel: return "misaligned_label";
        case FaultKind::kInvalidArgument: return "invalid_argument";
        case FaultKind::kHang: return "hang";
    }
    return "unknown";
}

namespace {

// Enough for the longest packet (2047 data words + header) plus the words after it.
constexpr size_t kPrefetchWords = 4096;
// Back-end queue depth; a full queue stalls the front end (counted as drain time).
constexpr size_t kMaxQueuedOps = 4096;
// Ops the front end collects before handing them to the back end in one go.
constexpr size_t kHandOverOps = 64;
// Flow words in a row without a single method word: a JUMP loop that can never make progress.
constexpr uint64_t kMaxFlowRun = uint64_t{1} << 20;

// Methods whose write does more than set a register.
constexpr std::array<bool, cmdbuf::kMethodCount> buildSideEffects() {
    std::array<bool, cmdbuf::kMethodCount> t{};
    for (Method m : {Method::NV406E_SET_REFERENCE, Method::NV406E_SET_CONTEXT_DMA_SEMAPHORE,
                     Method::NV406E_SEMAPHORE_OFFSET, Method::NV406E_SEMAPHORE_ACQUIRE,
                     Method::NV406E_SEMAPHORE_RELEASE, Method::NV4097_SET_CONTEXT_DMA_SEMAPHORE,
                     Method::NV4097_SET_CONTEXT_DMA_REPORT, Method::NV4097_SET_SEMAPHORE_OFFSET,
                     Method::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE, Method::NV4097_TEXTURE_READ_SEMAPHORE_RELEASE,
                     Method::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE, Method::NV4097_CLEAR_REPORT_VALUE,
                     Method::NV4097_GET_REPORT, Method::NV4097_SET_RENDER_ENABLE, Method::NV4097_SET_BEGIN_END,
                     Method::NV4097_DRAW_ARRAYS, Method::NV4097_DRAW_INDEX_ARRAY, Method::NV4097_INLINE_ARRAY,
                     Method::NV4097_ARRAY_ELEMENT16, Method::NV4097_ARRAY_ELEMENT32, Method::NV4097_CLEAR_SURFACE,
                     Method::NV4097_SET_TRANSFORM_CONSTANT, Method::NV4097_SET_INDEX_ARRAY_DMA,
                     Method::NV4097_WAIT_FOR_IDLE, Method::NV3089_IMAGE_IN, Method::NV4097_INVALIDATE_ZCULL})
        t[static_cast<size_t>(m)] = true;
    return t;
}
constexpr auto kSideEffect = buildSideEffects();

uint32_t regAddr(Method m, uint32_t index = 0) { return cmdbuf::methodInfo(m).address(index); }

std::string hex(uint32_t v) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%x", v);
    return b;
}

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

void nameThisThread(const std::string& name) {
    // Linux limits thread names to 15 characters.
    pthread_setname_np(pthread_self(), name.substr(0, 15).c_str());
}

// Relaxed single-writer counter bump (the reader only needs a recent value).
inline void bump(std::atomic<uint64_t>& a, uint64_t n = 1) { a.fetch_add(n, std::memory_order_relaxed); }

// RsxCounters as atomics (counters.inc, Rsx column): the RSX's threads bump, any thread reads.
struct AtomicCounters {
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Rsx(AtomicCounterOf<Type> name{};)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER

    RsxCounters load() const {
        RsxCounters c;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Rsx(c.name = counterLoad(name);)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
        return c;
    }
};

// The condition a draw or clear was issued under (SET_RENDER_ENABLE).
struct Condition {
    uint32_t mode = g::RenderEnableMode::always;
    uint32_t offset = 0;
    Location location = Location::kLocal;
    bool decided = false;  // kFrontEnd evaluation: already decided when queued
    bool pass = true;
};

struct DataRange {
    Location location;
    uint32_t offset;
    uint32_t bytes;
};

struct BackEndOp {
    enum class Kind : uint8_t { kDraw, kClear, kZpassEnable, kClearReport, kGetReport, kBackEndLabel, kTextureLabel, kBlit, kInvalidateZcull };
    explicit BackEndOp(Kind k, uint32_t a_ = 0, uint32_t b_ = 0, Location loc = Location::kLocal)
        : kind(k), a(a_), b(b_), location(loc) {}
    Kind kind;
    uint32_t a = 0;  // label offset / report offset / report type / enable / clear mask
    uint32_t b = 0;  // label value / report type
    Location location = Location::kLocal;
    Condition condition;
    DrawInfo draw;
    uint64_t clearBytes = 0;
    std::vector<DataRange> reads;  // memory a draw reads (kept only when an observer is set)
    std::shared_ptr<DrawState> state;  // the snapshot the rasterizer draws with
    std::shared_ptr<BlitState> blit;
    uint32_t get = 0;                  // IO offset of the word that issued it (for faults)
};

}  // namespace

class Rsx::Impl : public cmdbuf::DecoderVisitor {
public:
    explicit Impl(RsxConfig cfg) : m_cfg(std::move(cfg)), m_mem(m_cfg.localMemoryBytes) {
        m_regs.assign(cmdbuf::kRegisterSlots, 0);
        setResetState();
        m_constants = std::make_shared<std::vector<float>>(kTransformConstants * 4, 0.0f);
        if (m_cfg.programs) {
            const uint32_t n = m_cfg.rasterThreads ? m_cfg.rasterThreads : std::max(1u, std::thread::hardware_concurrency());
            RasterOptions ro;
            ro.zcull = m_cfg.zcull;
            ro.generalOnly = m_cfg.rasterPath == RasterPath::kGeneralOnly;
            ro.avx2 = m_cfg.rasterIsa != RasterIsa::kSse2 && __builtin_cpu_supports("avx2");
            m_isa = ro.avx2 ? RasterIsa::kAvx2 : RasterIsa::kSse2;
            m_raster = std::make_unique<Rasterizer>(n, m_cfg.name, ro);
        }
        m_buf.resize(kPrefetchWords);
        m_trace = m_cfg.trace;
        m_frontThread = std::thread([this] { frontEndLoop(); });
        if (m_cfg.backEndThread) m_backThread = std::thread([this] { backEndLoop(); });
    }

    ~Impl() {
        {
            std::lock_guard lk(m_mutex);
            m_stop.store(true);
        }
        m_doorCv.notify_all();
        m_workCv.notify_all();
        m_doneCv.notify_all();
        m_frontThread.join();
        if (m_backThread.joinable()) m_backThread.join();
    }

    // The register file after reset: OpenGL's initial state, as libgcm's cellGcmInit leaves it
    // (colour writes on, depth LESS with writes, stencil ALWAYS/KEEP with full masks, blend
    // ONE/ZERO/ADD, back-face culling state CCW, depth bounds [0, 1], a 4096² scissor).
    void setResetState() {
        auto set = [&](Method m, uint32_t v, uint32_t index = 0) { m_regs[regAddr(m, index) >> 2] = v; };
        set(Method::NV4097_SET_COLOR_MASK, 0x01010101);
        set(Method::NV4097_SET_COLOR_MASK_MRT, 0xFFF0);
        set(Method::NV4097_SET_DEPTH_FUNC, g::CompareFunc::LESS);
        set(Method::NV4097_SET_DEPTH_MASK, 1);
        for (Method m : {Method::NV4097_SET_STENCIL_FUNC, Method::NV4097_SET_BACK_STENCIL_FUNC, Method::NV4097_SET_ALPHA_FUNC})
            set(m, g::CompareFunc::ALWAYS);
        for (Method m : {Method::NV4097_SET_STENCIL_MASK, Method::NV4097_SET_STENCIL_FUNC_MASK, Method::NV4097_SET_BACK_STENCIL_MASK,
                         Method::NV4097_SET_BACK_STENCIL_FUNC_MASK})
            set(m, 0xFF);
        for (Method m : {Method::NV4097_SET_STENCIL_OP_FAIL, Method::NV4097_SET_STENCIL_OP_ZFAIL, Method::NV4097_SET_STENCIL_OP_ZPASS,
                         Method::NV4097_SET_BACK_STENCIL_OP_FAIL, Method::NV4097_SET_BACK_STENCIL_OP_ZFAIL,
                         Method::NV4097_SET_BACK_STENCIL_OP_ZPASS})
            set(m, g::StencilOp::KEEP);
        set(Method::NV4097_SET_BLEND_FUNC_SFACTOR, (g::BlendFactor::ONE << 16) | g::BlendFactor::ONE);
        set(Method::NV4097_SET_BLEND_FUNC_DFACTOR, 0);
        set(Method::NV4097_SET_BLEND_EQUATION, (g::BlendEquation::FUNC_ADD << 16) | g::BlendEquation::FUNC_ADD);
        set(Method::NV4097_SET_CULL_FACE, g::CullFace::BACK);
        set(Method::NV4097_SET_FRONT_FACE, g::FrontFace::CCW);
        set(Method::NV4097_SET_SHADE_MODE, g::ShadeMode::SMOOTH);
        set(Method::NV4097_SET_DEPTH_BOUNDS_MAX, std::bit_cast<uint32_t>(1.0f));
        set(Method::NV4097_SET_CLIP_MAX, std::bit_cast<uint32_t>(1.0f));
        set(Method::NV4097_SET_SCISSOR_HORIZONTAL, 4096u << 16);
        set(Method::NV4097_SET_SCISSOR_VERTICAL, 4096u << 16);
        // cellframe has no cellGcmBindZcull: every Z24S8 zeta surface has ZCULL memory, and
        // rejection starts enabled (SET_ZCULL_EN non-zero, as RPCS3 reads it; 0 turns it off).
        set(Method::NV4097_SET_ZCULL_EN, 1);
    }

    // ---- host API -------------------------------------------------------------------------
    RsxMemory& memory() { return m_mem; }
    const RsxConfig& config() const { return m_cfg; }

    void setGetPut(uint32_t get, uint32_t put) {
        std::unique_lock lk(m_mutex);
        // Only while idle: wait for the front end to reach its idle wait (it may be starting).
        m_doneCv.wait(lk, [&] { return m_faulted.load() || (m_frontIdle && m_completed == m_pushed); });
        m_fetch = get & ~3u;
        m_get.store(m_fetch, std::memory_order_release);
        m_put.store(put & ~3u, std::memory_order_release);
        m_doorCv.notify_all();
    }

    void setPut(uint32_t put) {
        m_put.store(put & ~3u, std::memory_order_release);
        { std::lock_guard lk(m_mutex); }
        m_doorCv.notify_all();
    }

    uint32_t put() const { return m_put.load(std::memory_order_acquire); }
    uint32_t get() const { return m_get.load(std::memory_order_acquire); }
    uint32_t ref() const { return m_ref.load(std::memory_order_acquire); }

    bool idleLocked() const {
        return m_frontIdle && m_get.load(std::memory_order_acquire) == m_put.load(std::memory_order_acquire) &&
               m_completed == m_pushed;
    }
    bool idle() const {
        std::lock_guard lk(m_mutex);
        return idleLocked();
    }

    WaitResult waitIdle(std::chrono::milliseconds timeout) {
        std::unique_lock lk(m_mutex);
        // After a fault, also wait for the front end to park and the back end to finish what was
        // queued before the fault, so counters and memory are final when this returns.
        const bool done = m_doneCv.wait_for(lk, timeout, [&] {
            return idleLocked() || (m_faulted.load() && m_frontIdle && m_completed == m_pushed);
        });
        if (m_faulted.load()) return WaitResult::kFaulted;
        return done ? WaitResult::kIdle : WaitResult::kTimeout;
    }

    std::optional<Fault> fault() const {
        std::lock_guard lk(m_faultMutex);
        return m_fault;
    }

    void raiseHang(const std::string& message) { setFault(FaultKind::kHang, m_get.load(), 0, message); }

    RasterIsa rasterIsa() const { return m_isa; }

    RsxCounters counters() const { return m_counters.load(); }

    uint64_t gpuTimeNs() const { return m_counters.gpuCycles.load(std::memory_order_relaxed) * timing::kNsPerCycle; }
    uint32_t registerValue(uint32_t address) const { return m_regs[(address & 0xFFFCu) >> 2]; }
    float transformConstant(uint32_t index, uint32_t component) const {
        CHECK_LT(index, kTransformConstants);
        CHECK_LT(component, 4u);
        return (*m_constants)[index * 4 + component];
    }

    // ---- decoder visitor (front-end thread) -----------------------------------------------
    void onNop(size_t, uint32_t) { ++m_batchNops; }
    void onPacket(size_t, const cmdbuf::PacketHeader& h) {
        ++m_batchPackets;
        m_batchMethodWords += h.count;
        m_flowRun = 0;
    }

    bool onMethod(size_t at, const cmdbuf::MethodCall& c) {
        m_regs[c.address >> 2] = c.value;
        if (!kSideEffect[static_cast<size_t>(c.method)]) return true;
        return execute(at, c);
    }

    bool onUnknownMethod(size_t at, uint32_t address, uint32_t value) {
        return fail(FaultKind::kUnknownMethod, at,
                    "no RSX method at register " + hex(address) + " (data word " + hex(value) + ")");
    }

    void onInvalid(size_t at, uint32_t word) {
        fail(FaultKind::kInvalidCommand, at, "word " + hex(word) + " is neither a method header nor a flow word");
    }

    void onJump(size_t at, uint32_t target, bool newStyle) {
        if (!countFlow(at)) return;
        bump(m_counters.jumps);
        const uint32_t self = addressOf(at);
        if (target == self) {
            if (!spinOnSelfJump(self, m_buf[at])) return;
            redirect(self);
            return;
        }
        if (!m_mem.translateIo(target, 4))
            return void(fail(FaultKind::kBadJumpTarget, at,
                             std::string(newStyle ? "new" : "old") + " JUMP to " + hex(target) +
                                 ", which is not mapped in IO space"));
        redirect(target);
    }

    void onCall(size_t at, uint32_t target) {
        if (!countFlow(at)) return;
        bump(m_counters.calls);
        if (m_callReturn)
            return void(fail(FaultKind::kNestedCall, at,
                             "CALL to " + hex(target) + " while the CALL from " + hex(*m_callReturn - 4) +
                                 " is active (one level only)"));
        if (!m_mem.translateIo(target, 4))
            return void(fail(FaultKind::kBadJumpTarget, at, "CALL to " + hex(target) + ", which is not mapped in IO space"));
        m_callReturn = addressOf(at) + 4;
        redirect(target);
    }

    void onReturn(size_t at) {
        if (!countFlow(at)) return;
        bump(m_counters.returns);
        if (!m_callReturn) return void(fail(FaultKind::kReturnWithoutCall, at, "RETURN with no active CALL"));
        const uint32_t back = *m_callReturn;
        m_callReturn.reset();
        redirect(back);
    }

private:
    // ---- front end --------------------------------------------------------------------------
    uint32_t addressOf(size_t at) const { return m_bufBase + static_cast<uint32_t>(at * 4); }

    void redirect(uint32_t target) {
        m_redirect = true;
        m_redirectTo = target;
    }

    bool countFlow(size_t at) {
        if (++m_flowRun > kMaxFlowRun) {
            fail(FaultKind::kHang, at, "JUMP/CALL loop: " + std::to_string(kMaxFlowRun) + " flow words without a command");
            return false;
        }
        return true;
    }

    // Records the first fault; the FIFO stops consuming. Callable from any thread.
    void setFault(FaultKind kind, uint32_t get, uint32_t word, const std::string& message) {
        {
            std::lock_guard lk(m_faultMutex);
            if (m_fault) return;
            m_fault = Fault{kind, get, word, message};
        }
        {
            std::lock_guard lk(m_mutex);
            m_faulted.store(true);
        }
        if (m_trace) m_trace->instant(std::string("fault: ") + faultKindName(kind), "rsx", m_trace->nowNs());
        m_doorCv.notify_all();
        m_doneCv.notify_all();
        m_workCv.notify_all();
    }

    bool fail(FaultKind kind, size_t at, const std::string& message) {
        const uint32_t addr = addressOf(at);
        m_get.store(addr, std::memory_order_release);  // get points at the faulting word
        setFault(kind, addr, m_buf[at], message);
        m_failed = true;
        return false;
    }

    bool stopping() const { return m_stop.load(std::memory_order_relaxed) || m_faulted.load(std::memory_order_relaxed); }

    void frontEndLoop() {
        nameThisThread(m_cfg.name + " FIFO");
        if (m_trace) m_trace->nameCurrentThread(m_cfg.name + " FIFO");
        while (true) {
            {
                // Idle: get == put (or faulted). m_fetch is touched by the host only here, under the lock.
                std::unique_lock lk(m_mutex);
                m_frontIdle = true;
                m_doneCv.notify_all();
                m_doorCv.wait(lk, [&] {
                    return m_stop.load() || (!m_faulted.load() && m_put.load(std::memory_order_acquire) != m_fetch);
                });
                if (m_stop.load()) return;
                m_frontIdle = false;
            }
            while (!stopping()) {
                const uint32_t p = m_put.load(std::memory_order_acquire);
                if (m_fetch == p) break;
                runBatch(p);
            }
            if (!m_faulted.load()) m_get.store(m_fetch, std::memory_order_release);
        }
    }

    // Fetches up to kPrefetchWords from get (the RSX's own prefetch), decodes and executes them.
    void runBatch(uint32_t put) {
        const uint32_t start = m_fetch;
        const size_t contiguous = m_mem.ioContiguousBytes(start);
        if (contiguous == 0) {
            m_bufBase = start;
            m_buf[0] = 0;
            fail(FaultKind::kBadAddress, 0, "FIFO get " + hex(start) + " is not in mapped main memory");
            return;
        }
        // put may be behind get (a ring that wrapped through a JUMP) or in another region: then
        // the stream must leave this region by a JUMP before its end.
        const bool putHere = put > start && put - start <= contiguous;
        const size_t bytes = putHere ? put - start : contiguous;
        const size_t words = std::min(bytes / 4, kPrefetchWords);
        uint32_t* src = reinterpret_cast<uint32_t*>(m_mem.translateIo(start, words * 4));
        CHECK(src);
        // Acquire loads: a slot an SPU patched (release) is seen together with its sub-list.
        for (size_t i = 0; i < words; ++i) m_buf[i] = std::atomic_ref<uint32_t>(src[i]).load(std::memory_order_acquire);
        if (m_cfg.observer) m_cfg.observer->onFetchBatch(start, static_cast<uint32_t>(words * 4), m_issued);
        m_bufBase = start;
        m_failed = false;
        m_redirect = false;
        const uint64_t t0 = m_trace && m_trace->enabled() ? m_trace->nowNs() : 0;

        size_t at = 0;
        uint64_t flowWords = 0;
        while (at < words) {
            const size_t n = cmdbuf::decodePacket(std::span<const uint32_t>(m_buf.data() + at, words - at), *this, at);
            if (n == 0) {
                // The packet at `at` is longer than what was fetched.
                if (words * 4 < bytes) break;  // the prefetch was full: refetch from its header
                if (putHere) {                 // put lies inside the packet: wait for the rest
                    m_fetch = addressOf(at);
                    flush(at, flowWords);
                    if (!flushOps(at)) return;
                    waitForRestOfPacket(at, put);
                    return;
                }
                fail(FaultKind::kBadAddress, at,
                     "packet of " + std::to_string(cmdbuf::headerCount(m_buf[at])) +
                         " words runs past the end of its mapped region");
                break;
            }
            if (m_failed) break;  // get already points at the faulting word
            const cmdbuf::WordType t = cmdbuf::classifyWord(m_buf[at]);
            if (t != cmdbuf::WordType::kIncreasingMethod && t != cmdbuf::WordType::kNonIncreasingMethod) ++flowWords;
            at += n;
            if (m_redirect) break;
            if (stopping()) break;
        }
        if (m_failed) {
            flush(at, flowWords);
            flushOps(at);  // work queued before the fault still executes
            return;
        }
        m_fetch = m_redirect ? m_redirectTo : addressOf(at);
        flush(at, flowWords);
        if (!flushOps(at)) return;
        m_get.store(m_fetch, std::memory_order_release);  // published only after the words were consumed
        if (t0) m_trace->complete("fetch", "rsx", t0, m_trace->nowNs() - t0, {{"words", static_cast<int64_t>(at)}});
    }

    void flush(size_t words, uint64_t flowWords) {
        bump(m_counters.wordsRead, words);
        bump(m_counters.methodWords, m_batchMethodWords);
        bump(m_counters.packets, m_batchPackets);
        bump(m_counters.nops, m_batchNops);
        addCycles(m_batchMethodWords * timing::kCyclesPerMethodWord + flowWords * timing::kCyclesPerFlowWord + m_batchNops);
        m_batchMethodWords = m_batchPackets = m_batchNops = 0;
    }

    // put lies inside a packet: the host has not finished writing it. Wait for put to move.
    void waitForRestOfPacket(size_t at, uint32_t put) {
        m_get.store(m_fetch, std::memory_order_release);
        std::unique_lock lk(m_mutex);
        const bool moved = m_doorCv.wait_for(lk, m_cfg.watchdog, [&] {
            return m_stop.load() || m_faulted.load() || m_put.load(std::memory_order_acquire) != put;
        });
        lk.unlock();
        if (!moved)
            fail(FaultKind::kHang, at,
                 "packet at " + hex(m_fetch) + " needs " + std::to_string(cmdbuf::headerCount(m_buf[at])) +
                     " data words but put stays at " + hex(put));
    }

    // A JUMP to its own address: an unpatched slot. Wait (backing off to sleeps) until the word
    // changes; the time is GPU starvation.
    bool spinOnSelfJump(uint32_t address, uint32_t word) {
        uint32_t* p = reinterpret_cast<uint32_t*>(m_mem.translateIo(address, 4));
        CHECK(p);
        if (!flushOps((address - m_bufBase) / 4)) return false;  // earlier work (fences!) must not wait for the slot
        m_get.store(address, std::memory_order_release);  // the host sees get parked on the slot
        const uint64_t t0 = nowNs();
        Backoff backoff;
        bool patched = false;
        while (!stopping()) {
            if (std::atomic_ref<uint32_t>(*p).load(std::memory_order_acquire) != word) {
                patched = true;
                break;
            }
            if (nowNs() - t0 > static_cast<uint64_t>(m_cfg.watchdog.count()) * 1000000) break;
            backoff.pause();
        }
        const uint64_t waited = nowNs() - t0;
        bump(m_counters.starvationNs, waited);
        if (m_trace) m_trace->complete("starvation (slot " + hex(address) + ")", "rsx.wait", m_trace->nowNs() - waited, waited);
        if (patched || stopping()) return patched;
        const size_t at = (address - m_bufBase) / 4;
        fail(FaultKind::kHang, at,
             "JUMP to itself at " + hex(address) + " was never patched (waited " +
                 std::to_string(m_cfg.watchdog.count()) + " ms)");
        return false;
    }

    uint32_t reg(Method m, uint32_t index = 0) const { return m_regs[regAddr(m, index) >> 2]; }

    bool checkLabelOffset(size_t at, Method m, uint32_t offset) {
        if (RsxMemory::validLabelOffset(offset)) return true;
        return fail(FaultKind::kMisalignedLabel, at,
                    std::string(cmdbuf::methodInfo(m).name) + " " + hex(offset) +
                        ": labels are 16-byte aligned offsets in the 4 KB semaphore area");
    }

    Location reportLocation() const {
        return reg(Method::NV4097_SET_CONTEXT_DMA_REPORT) == g::ContextDma::REPORT_LOCATION_MAIN ? Location::kMain
                                                                                                : Location::kLocal;
    }
    bool validReport(Location loc, uint32_t offset) {
        if (loc == Location::kLocal) return RsxMemory::validReportOffset(offset);
        return offset % kReportStride == 0 && offset < (1u << 24) && m_mem.translateIo(kMainReportIoBase + offset, 16);
    }

    bool execute(size_t at, const cmdbuf::MethodCall& c) {
        switch (c.method) {
            case Method::NV406E_SET_REFERENCE:
                if (!drain(at, "SET_REFERENCE")) return false;
                m_ref.store(c.value, std::memory_order_release);
                return true;
            case Method::NV406E_SET_CONTEXT_DMA_SEMAPHORE:
            case Method::NV4097_SET_CONTEXT_DMA_SEMAPHORE:
                if (c.value == g::ContextDma::SEMAPHORE_RW || c.value == g::ContextDma::SEMAPHORE_R) return true;
                return fail(FaultKind::kInvalidArgument, at, "semaphore context DMA " + hex(c.value) + " is not SEMAPHORE_RW/R");
            case Method::NV4097_SET_CONTEXT_DMA_REPORT:
                if (c.value == g::ContextDma::REPORT_LOCATION_LOCAL || c.value == g::ContextDma::REPORT_LOCATION_MAIN)
                    return true;
                return fail(FaultKind::kInvalidArgument, at, "report context DMA " + hex(c.value) + " is not a report location");
            case Method::NV406E_SEMAPHORE_OFFSET:
            case Method::NV4097_SET_SEMAPHORE_OFFSET: return checkLabelOffset(at, c.method, c.value);
            case Method::NV406E_SEMAPHORE_ACQUIRE: return acquire(at, reg(Method::NV406E_SEMAPHORE_OFFSET), c.value);
            case Method::NV406E_SEMAPHORE_RELEASE: {
                const uint32_t off = reg(Method::NV406E_SEMAPHORE_OFFSET);
                if (!checkLabelOffset(at, Method::NV406E_SEMAPHORE_OFFSET, off)) return false;
                m_mem.labelAt(off).store(c.value, std::memory_order_release);  // the command label: now
                bump(m_counters.commandLabelWrites);
                if (m_cfg.observer) m_cfg.observer->onLabelWrite(off / kLabelStride, c.value, LabelWriter::kCommand);
                return true;
            }
            case Method::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE:
            case Method::NV4097_TEXTURE_READ_SEMAPHORE_RELEASE: {
                const uint32_t off = reg(Method::NV4097_SET_SEMAPHORE_OFFSET);
                if (!checkLabelOffset(at, Method::NV4097_SET_SEMAPHORE_OFFSET, off)) return false;
                const bool backEnd = c.method == Method::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE;
                BackEndOp op{backEnd ? BackEndOp::Kind::kBackEndLabel : BackEndOp::Kind::kTextureLabel};
                op.a = off;
                op.b = backEnd ? backEndSemaphoreValue(c.value) : c.value;
                // The back end is idle: every earlier operation is complete, so the label lands
                // now, in the front end, without handing it to the back-end thread and waking it.
                // The ordering is the same (a fence per block costs what one per frame does).
                if (m_cfg.backEndThread && backEndIdle()) {
                    executeOp(op);
                    return true;
                }
                return push(at, std::move(op));
            }
            case Method::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE: {
                BackEndOp op{BackEndOp::Kind::kZpassEnable};
                op.a = c.value & 1u;
                return push(at, std::move(op));
            }
            case Method::NV4097_CLEAR_REPORT_VALUE:
                if (c.value < g::ReportType::ZPASS_PIXEL_CNT || c.value > g::ReportType::ZCULL_STATS3)
                    return fail(FaultKind::kInvalidArgument, at, "CLEAR_REPORT_VALUE type " + std::to_string(c.value));
                return push(at, BackEndOp{BackEndOp::Kind::kClearReport, c.value});
            case Method::NV4097_GET_REPORT: {
                const auto r = args::NV4097_GET_REPORT::unpack(c.value);
                if (r.type < g::ReportType::ZPASS_PIXEL_CNT || r.type > g::ReportType::ZCULL_STATS3)
                    return fail(FaultKind::kInvalidArgument, at, "GET_REPORT type " + std::to_string(r.type));
                const Location loc = reportLocation();
                if (!validReport(loc, r.offset))
                    return fail(FaultKind::kBadAddress, at, "GET_REPORT offset " + hex(r.offset) + " is not a report entry");
                BackEndOp op{BackEndOp::Kind::kGetReport, r.offset, r.type, loc};
                return push(at, std::move(op));
            }
            case Method::NV4097_SET_RENDER_ENABLE: {
                const auto r = args::NV4097_SET_RENDER_ENABLE::unpack(c.value);
                if (r.mode != g::RenderEnableMode::always && r.mode != g::RenderEnableMode::conditional)
                    return fail(FaultKind::kInvalidArgument, at, "SET_RENDER_ENABLE mode " + std::to_string(r.mode));
                const Location loc = reportLocation();
                if (r.mode == g::RenderEnableMode::conditional && !validReport(loc, r.report))
                    return fail(FaultKind::kBadAddress, at,
                                "SET_RENDER_ENABLE report " + hex(r.report) + " is not a report entry");
                m_condition = Condition{r.mode, r.report, loc};
                return true;
            }
            case Method::NV4097_SET_BEGIN_END: return beginEnd(at, c.value);
            case Method::NV4097_DRAW_ARRAYS:
            case Method::NV4097_DRAW_INDEX_ARRAY: {
                if (!m_draw.open) return fail(FaultKind::kInvalidArgument, at, std::string(cmdbuf::methodInfo(c.method).name) + " outside SET_BEGIN_END");
                const bool indexed = c.method == Method::NV4097_DRAW_INDEX_ARRAY;
                if (m_draw.info.ranges > 0 && m_draw.info.indexed != indexed)
                    return fail(FaultKind::kInvalidArgument, at, "DRAW_ARRAYS and DRAW_INDEX_ARRAY mixed in one primitive");
                const auto d = args::NV4097_DRAW_ARRAYS::unpack(c.value);
                if (m_draw.info.ranges == 0) m_draw.info.firstVertex = d.first;
                m_draw.info.indexed = indexed;
                ++m_draw.info.ranges;
                if (m_raster) m_draw.ranges.push_back({d.first, d.count});
                m_draw.info.vertexCount += d.count;
                m_draw.minFirst = std::min(m_draw.minFirst, d.first);
                m_draw.maxEnd = std::max(m_draw.maxEnd, d.first + d.count);
                return true;
            }
            case Method::NV4097_INLINE_ARRAY:
            case Method::NV4097_ARRAY_ELEMENT16:
            case Method::NV4097_ARRAY_ELEMENT32:
                if (!m_draw.open) return fail(FaultKind::kInvalidArgument, at, std::string(cmdbuf::methodInfo(c.method).name) + " outside SET_BEGIN_END");
                m_draw.info.inlineVertices = true;
                m_draw.info.vertexCount += c.method == Method::NV4097_ARRAY_ELEMENT16 ? 2 : 1;
                return true;
            case Method::NV4097_CLEAR_SURFACE: {
                BackEndOp op{BackEndOp::Kind::kClear, c.value & 0xF3u};
                op.get = addressOf(at);
                if (m_raster) {
                    op.state = snapshot();
                    op.state->clearMask = c.value & 0xF3u;
                }
                op.condition = condition();
                op.clearBytes = clearBytes(c.value);
                return push(at, std::move(op));
            }
            case Method::NV4097_SET_TRANSFORM_CONSTANT: {
                const uint32_t slot = reg(Method::NV4097_SET_TRANSFORM_CONSTANT_LOAD) + c.index / 4;
                if (slot >= kTransformConstants)
                    return fail(FaultKind::kInvalidArgument, at,
                                "transform constant " + std::to_string(slot) + " (of " + std::to_string(kTransformConstants) + ")");
                // Copy on write: queued draws keep the constants they were issued with.
                // A queued draw may still read the constants it was issued with: once any draw took
                // them, the next write copies first. (use_count() is a relaxed read; it would not
                // order this write after the back end's last read of the old buffer.)
                if (m_constantsShared) {
                    m_constants = std::make_shared<std::vector<float>>(*m_constants);
                    m_constantsShared = false;
                }
                (*m_constants)[slot * 4 + c.index % 4] = std::bit_cast<float>(c.value);
                return true;
            }
            case Method::NV4097_SET_INDEX_ARRAY_DMA: {
                const auto d = args::NV4097_SET_INDEX_ARRAY_DMA::unpack(c.value);
                if (d.location > g::Location::MAIN || d.type > g::IndexType::U16)
                    return fail(FaultKind::kInvalidArgument, at, "SET_INDEX_ARRAY_DMA " + hex(c.value));
                return true;
            }
            case Method::NV4097_WAIT_FOR_IDLE: return drain(at, "WAIT_FOR_IDLE");
            case Method::NV4097_INVALIDATE_ZCULL: return push(at, BackEndOp{BackEndOp::Kind::kInvalidateZcull});
            case Method::NV3089_IMAGE_IN: {
                // Writing IMAGE_IN starts the scaled blit with the NV3089/NV3062 state as it is now.
                BackEndOp op{BackEndOp::Kind::kBlit};
                op.get = addressOf(at);
                op.blit = std::make_shared<BlitState>(BlitState::fromRegisters(m_regs.data()));
                return push(at, std::move(op));
            }
            default: return true;
        }
    }

    std::shared_ptr<DrawState> snapshot() {
        auto st = std::make_shared<DrawState>();
        DrawState::decode(m_regs.data(), *st);
        st->constants = m_constants;
        m_constantsShared = true;
        return st;
    }

    Condition condition() {
        Condition c = m_condition;
        if (m_cfg.conditional == ConditionalEvaluation::kFrontEnd && c.mode == g::RenderEnableMode::conditional) {
            c.decided = true;
            c.pass = reportValue(c.location, c.offset) != 0;  // memory as it is now
        }
        return c;
    }

    uint64_t clearBytes(uint32_t mask) const {
        const auto clipH = args::NV4097_SET_SURFACE_CLIP_HORIZONTAL::unpack(reg(Method::NV4097_SET_SURFACE_CLIP_HORIZONTAL));
        const auto clipV = args::NV4097_SET_SURFACE_CLIP_VERTICAL::unpack(reg(Method::NV4097_SET_SURFACE_CLIP_VERTICAL));
        const uint64_t pixels = uint64_t{clipH.width} * clipV.height;
        const uint64_t perPixel = ((mask & 0x3u) ? 4 : 0) + ((mask & 0xF0u) ? 4 : 0);
        return pixels * perPixel;
    }

    bool beginEnd(size_t at, uint32_t primitive) {
        if (primitive != g::Primitive::END) {
            if (primitive > g::Primitive::POLYGON)
                return fail(FaultKind::kInvalidArgument, at, "SET_BEGIN_END primitive " + std::to_string(primitive));
            if (m_draw.open) return fail(FaultKind::kInvalidArgument, at, "SET_BEGIN_END while a primitive is open");
            m_draw = OpenDraw{};
            m_drawReads.clear();
            m_draw.open = true;
            m_draw.info.primitive = primitive;
            return true;
        }
        if (!m_draw.open) return fail(FaultKind::kInvalidArgument, at, "SET_BEGIN_END END with no primitive open");
        m_draw.open = false;
        if (m_draw.info.vertexCount == 0) return true;  // nothing to draw
        if (!m_draw.info.inlineVertices && !validateArrays(at)) return false;
        BackEndOp op{BackEndOp::Kind::kDraw};
        op.get = addressOf(at);
        if (m_raster) {
            if (m_draw.info.inlineVertices)
                return fail(FaultKind::kInvalidArgument, at, "INLINE_ARRAY / ARRAY_ELEMENT draws are not rasterized");
            const uint32_t slot = reg(Method::NV4097_SET_TRANSFORM_PROGRAM_START);
            if (!m_cfg.programs->vertex(slot))
                return fail(FaultKind::kInvalidArgument, at, "no vertex program is registered at slot " + std::to_string(slot));
            op.state = snapshot();
            op.state->primitive = m_draw.info.primitive;
            op.state->indexed = m_draw.info.indexed;
            op.state->ranges = std::move(m_draw.ranges);
        }
        op.reads = std::move(m_drawReads);
        m_drawReads.clear();
        op.draw = m_draw.info;
        op.draw.sequence = m_drawSequence++;
        op.condition = condition();
        return push(at, std::move(op));
    }

    // A draw may only fetch memory that exists: every enabled vertex attribute over the vertex
    // range, and the index range of an indexed draw.
    bool validateArrays(size_t at) {
        uint32_t minVertex = m_draw.minFirst, maxVertex = m_draw.maxEnd - 1;
        if (m_draw.info.indexed) {
            const auto dma = args::NV4097_SET_INDEX_ARRAY_DMA::unpack(reg(Method::NV4097_SET_INDEX_ARRAY_DMA));
            const uint32_t base = reg(Method::NV4097_SET_INDEX_ARRAY_ADDRESS);
            const uint32_t size = dma.type == g::IndexType::U16 ? 2 : 4;
            const Location loc = dma.location == g::Location::MAIN ? Location::kMain : Location::kLocal;
            const uint64_t first = uint64_t{base} + uint64_t{m_draw.minFirst} * size;
            const uint64_t bytes = uint64_t{m_draw.maxEnd - m_draw.minFirst} * size;
            const uint8_t* p = first <= UINT32_MAX ? m_mem.translate(loc, static_cast<uint32_t>(first), bytes) : nullptr;
            if (p && m_cfg.observer) m_drawReads.push_back({loc, static_cast<uint32_t>(first), static_cast<uint32_t>(bytes)});
            if (!p)
                return fail(FaultKind::kBadAddress, at,
                            "index array " + hex(base) + " (" + (loc == Location::kMain ? "main" : "local") +
                                ") does not hold indices " + std::to_string(m_draw.minFirst) + ".." +
                                std::to_string(m_draw.maxEnd - 1));
            minVertex = UINT32_MAX;
            maxVertex = 0;
            for (uint64_t i = 0; i < bytes / size; ++i) {
                uint32_t v;
                if (size == 2) {
                    uint16_t s;
                    std::memcpy(&s, p + i * 2, 2);
                    v = s;
                } else {
                    std::memcpy(&v, p + i * 4, 4);
                }
                minVertex = std::min(minVertex, v);
                maxVertex = std::max(maxVertex, v);
            }
            const uint32_t baseIndex = reg(Method::NV4097_SET_VERTEX_DATA_BASE_INDEX);
            minVertex += baseIndex;
            maxVertex += baseIndex;
        }
        bool anyArray = false;
        const uint32_t baseOffset = reg(Method::NV4097_SET_VERTEX_DATA_BASE_OFFSET);
        for (uint32_t i = 0; i < 16; ++i) {
            const auto fmt = args::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT::unpack(reg(Method::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT, i));
            if (fmt.size == 0) continue;  // attribute disabled
            anyArray = true;
            uint32_t component = 0;
            switch (fmt.type) {
                case g::VertexType::F:
                case g::VertexType::CMP: component = 4; break;
                case g::VertexType::S1:
                case g::VertexType::SF:
                case g::VertexType::S32K: component = 2; break;
                case g::VertexType::UB:
                case g::VertexType::UB256: component = 1; break;
                default:
                    return fail(FaultKind::kInvalidArgument, at,
                                "vertex attribute " + std::to_string(i) + " has type " + std::to_string(fmt.type));
            }
            const uint32_t element = fmt.type == g::VertexType::CMP ? 4 : component * fmt.size;
            const auto off = args::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET::unpack(reg(Method::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET, i));
            const Location loc = off.location == g::Location::MAIN ? Location::kMain : Location::kLocal;
            const uint64_t lo = uint64_t{off.offset} + baseOffset + uint64_t{minVertex} * fmt.stride;
            const uint64_t hi = uint64_t{off.offset} + baseOffset + uint64_t{maxVertex} * fmt.stride + element;
            const bool inside = lo <= UINT32_MAX && m_mem.translate(loc, static_cast<uint32_t>(lo), hi - lo);
            if (inside && m_cfg.observer) m_drawReads.push_back({loc, static_cast<uint32_t>(lo), static_cast<uint32_t>(hi - lo)});
            if (!inside)
                return fail(FaultKind::kBadAddress, at,
                            "vertex attribute " + std::to_string(i) + " at " + hex(off.offset) + " (" +
                                (loc == Location::kMain ? "main" : "local") + ", stride " + std::to_string(fmt.stride) +
                                ") does not hold vertices " + std::to_string(minVertex) + ".." + std::to_string(maxVertex));
        }
        if (!anyArray) return fail(FaultKind::kInvalidArgument, at, "draw with no vertex array enabled");
        return true;
    }

    bool acquire(size_t at, uint32_t offset, uint32_t value) {
        if (!checkLabelOffset(at, Method::NV406E_SEMAPHORE_OFFSET, offset)) return false;
        std::atomic<uint32_t>& label = m_mem.labelAt(offset);
        if (label.load(std::memory_order_acquire) == value) return true;
        if (!flushOps(at)) return false;
        m_get.store(addressOf(at), std::memory_order_release);  // get parked on the acquire
        const uint64_t t0 = nowNs();
        Backoff backoff;
        bool met = false;
        while (!stopping()) {
            if (label.load(std::memory_order_acquire) == value) {
                met = true;
                break;
            }
            if (nowNs() - t0 > static_cast<uint64_t>(m_cfg.watchdog.count()) * 1000000) break;
            backoff.pause();
        }
        const uint64_t waited = nowNs() - t0;
        bump(m_counters.acquireStallNs, waited);
        if (m_trace)
            m_trace->complete("SEMAPHORE_ACQUIRE label " + std::to_string(offset / kLabelStride), "rsx.wait",
                              m_trace->nowNs() - waited, waited, {{"value", value}});
        if (met || m_stop.load()) return met;
        if (m_faulted.load()) return false;
        return fail(FaultKind::kHang, at,
                    "SEMAPHORE_ACQUIRE: label " + std::to_string(offset / kLabelStride) + " (offset " + hex(offset) +
                        ") never equalled " + hex(value) + " (it holds " + hex(label.load()) + ")");
    }

    // Waits until the back end has executed everything queued so far.
    bool drain(size_t at, const char* why) {
        if (!m_cfg.backEndThread) return true;
        if (!flushOps(at)) return false;
        const uint64_t t0 = nowNs();
        std::unique_lock lk(m_mutex);
        const uint64_t target = m_pushed;
        const bool done = m_doneCv.wait_for(lk, m_cfg.watchdog, [&] { return m_stop.load() || m_faulted.load() || m_completed >= target; });
        const uint64_t pending = m_pushed - m_completed;
        lk.unlock();
        bump(m_counters.drainNs, nowNs() - t0);
        if (m_stop.load() || m_faulted.load()) return false;
        if (!done)
            return fail(FaultKind::kHang, at,
                        std::string(why) + ": the back end did not finish its " + std::to_string(pending) +
                            " queued operations in time");
        return true;
    }

    // Queues back-end work. Ops collect in a local batch that is handed over once per FIFO batch,
    // before every front-end wait, or when it grows large: one lock per batch, not per op.
    // Front end: nothing is queued or running in the back end.
    bool backEndIdle() {
        if (!m_pending.empty()) return false;
        std::lock_guard lk(m_mutex);
        return m_queue.empty() && m_completed == m_pushed;
    }

    bool push(size_t at, BackEndOp&& op) {
        ++m_issued;
        if (!m_cfg.backEndThread) {
            retireOp(op);
            return true;
        }
        m_pending.push_back(std::move(op));
        if (m_pending.size() >= kHandOverOps) return flushOps(at);
        return true;
    }

    bool flushOps(size_t at) {
        if (m_pending.empty()) return true;
        std::unique_lock lk(m_mutex);
        if (m_queue.size() >= kMaxQueuedOps) {
            const uint64_t t0 = nowNs();
            const bool room = m_doneCv.wait_for(lk, m_cfg.watchdog, [&] {
                return m_stop.load() || m_faulted.load() || m_queue.size() < kMaxQueuedOps;
            });
            bump(m_counters.drainNs, nowNs() - t0);
            if (m_stop.load() || m_faulted.load()) return false;
            if (!room) {
                lk.unlock();
                return fail(FaultKind::kHang, at, "the back end's queue stayed full");
            }
        }
        const bool wake = m_backEndWaiting;  // the back end sleeps only on an empty queue
        m_queue.insert(m_queue.end(), std::make_move_iterator(m_pending.begin()), std::make_move_iterator(m_pending.end()));
        m_pushed += m_pending.size();
        m_pending.clear();
        lk.unlock();
        if (wake) m_workCv.notify_one();
        return true;
    }

    // ---- back end ---------------------------------------------------------------------------
    void backEndLoop() {
        nameThisThread(m_cfg.name + " back end");
        if (m_trace) m_trace->nameCurrentThread(m_cfg.name + " back end");
        std::vector<BackEndOp> batch;
        while (true) {
            {
                std::unique_lock lk(m_mutex);
                m_backEndWaiting = true;
                m_workCv.wait(lk, [&] { return m_stop.load() || !m_queue.empty(); });
                m_backEndWaiting = false;
                if (m_stop.load()) return;
                batch.assign(std::make_move_iterator(m_queue.begin()), std::make_move_iterator(m_queue.end()));
                m_queue.clear();
            }
            for (const BackEndOp& op : batch) retireOp(op);
            {
                std::lock_guard lk(m_mutex);
                m_completed += batch.size();
            }
            m_doneCv.notify_all();
        }
    }

    uint32_t reportValue(Location loc, uint32_t offset) const {
        if (loc == Location::kLocal) return m_mem.readReport(offset).value;
        const uint8_t* p = m_mem.translate(Location::kMain, kMainReportIoBase + offset, 16);
        if (!p) return 0;
        return std::atomic_ref<uint32_t>(*reinterpret_cast<uint32_t*>(const_cast<uint8_t*>(p) + 8)).load(std::memory_order_acquire);
    }

    bool passes(const Condition& c) const {
        if (c.mode != g::RenderEnableMode::conditional) return true;
        if (c.decided) return c.pass;
        return reportValue(c.location, c.offset) != 0;  // every earlier report has landed
    }

    // Executes one op and tells the observer it is done (the op's memory reads are over).
    void retireOp(const BackEndOp& op) {
        executeOp(op);
        ++m_retired;
        if (m_cfg.observer) m_cfg.observer->onRetire(m_retired);
    }

    // The fragment program descriptor and its constants, as the draw is about to read them.
    void reportProgramRead(const BackEndOp& op) {
        const DrawState& s = *op.state;
        if (!s.hasFragmentProgram) return;
        const uint8_t* d = m_mem.translate(s.programLocation, s.programOffset, 8);
        if (!d) return;
        uint32_t count = 0;
        std::memcpy(&count, d + 4, 4);
        m_cfg.observer->onRead(s.programLocation, s.programOffset, 8 + std::min<uint32_t>(count, 4096) * 16);
    }

    void executeOp(const BackEndOp& op) {
        switch (op.kind) {
            case BackEndOp::Kind::kDraw: {
                if (!passes(op.condition)) {
                    bump(m_counters.drawsSkipped);
                    return;
                }
                bump(m_counters.draws);
                bump(m_counters.drawsByPrimitive[op.draw.primitive]);
                if (m_cfg.observer) {
                    for (const DataRange& r : op.reads) m_cfg.observer->onRead(r.location, r.offset, r.bytes);
                    if (op.state) reportProgramRead(op);
                }
                bump(m_counters.vertices, op.draw.vertexCount);
                if (m_raster && op.state) {
                    rasterize(op);
                    return;
                }
                const uint64_t samples = m_cfg.sampleCounter ? m_cfg.sampleCounter(op.draw) : 0;
                bump(m_counters.samplesPassed, samples);
                if (m_zpassEnabled) m_zpassCount += samples;
                const double triangles = op.draw.primitive >= g::Primitive::TRIANGLES ? op.draw.vertexCount / 3.0 : 0.0;
                addCycles(static_cast<uint64_t>(timing::kCyclesPerDraw + op.draw.vertexCount * timing::kCyclesPerVertex +
                                                triangles * timing::kCyclesPerTriangle +
                                                static_cast<double>(samples) / timing::kSamplesPerCycleColor));
                return;
            }
            case BackEndOp::Kind::kClear:
                if (!passes(op.condition)) {
                    bump(m_counters.clearsSkipped);
                    return;
                }
                bump(m_counters.clears);
                if (m_raster && op.state) {
                    DrawStats st;
                    std::string error;
                    if (!m_raster->clear(*op.state, m_mem, st, &error)) setFault(FaultKind::kBadAddress, op.get, 0, "CLEAR_SURFACE: " + error);
                    addCycles(timing::kCyclesPerClear + static_cast<uint64_t>(static_cast<double>(st.clearedBytes) / timing::kBytesPerCycle));
                    return;
                }
                addCycles(timing::kCyclesPerClear + static_cast<uint64_t>(static_cast<double>(op.clearBytes) / timing::kBytesPerCycle));
                return;
            case BackEndOp::Kind::kZpassEnable: m_zpassEnabled = op.a != 0; return;
            case BackEndOp::Kind::kClearReport:
                if (op.a == g::ReportType::ZPASS_PIXEL_CNT) m_zpassCount = 0;
                else m_zcullStats = {};  // any ZCULL_STATS type clears the four statistics
                return;
            case BackEndOp::Kind::kInvalidateZcull:
                if (m_raster) m_raster->invalidateZcull();
                return;
            case BackEndOp::Kind::kGetReport: {
                addCycles(timing::kCyclesPerReportWrite);
                // ZCULL statistics (docs/GPU_EMU.md "ZCULL"): cellframe's definitions, since Sony's are
                // not public — samples rejected, (triangle, block) pairs rejected and tested, and the
                // samples that went on to per-sample tests, while SET_ZCULL_STATS_ENABLE was on.
                uint64_t v = m_zpassCount;
                switch (op.b) {
                    case g::ReportType::ZCULL_STATS: v = m_zcullStats.rejectedSamples; break;
                    case g::ReportType::ZCULL_STATS1: v = m_zcullStats.pairsRejected; break;
                    case g::ReportType::ZCULL_STATS2: v = m_zcullStats.pairsTested; break;
                    case g::ReportType::ZCULL_STATS3: v = m_zcullStats.samplesTested; break;
                    default: break;
                }
                ReportEntry e{gpuTimeNs(), static_cast<uint32_t>(std::min<uint64_t>(v, UINT32_MAX)), 0};
                if (op.location == Location::kLocal) {
                    m_mem.writeReport(op.a, e);
                } else if (uint8_t* p = m_mem.translate(Location::kMain, kMainReportIoBase + op.a, 16)) {
                    std::atomic_ref<uint64_t>(*reinterpret_cast<uint64_t*>(p)).store(e.timestamp, std::memory_order_relaxed);
                    std::atomic_ref<uint32_t>(*reinterpret_cast<uint32_t*>(p + 12)).store(0, std::memory_order_relaxed);
                    std::atomic_ref<uint32_t>(*reinterpret_cast<uint32_t*>(p + 8)).store(e.value, std::memory_order_release);
                }
                bump(m_counters.reportsWritten);
                return;
            }
            case BackEndOp::Kind::kBlit: {
                bump(m_counters.blits);
                if (!m_raster) return;  // the modelled-GPU mode counts blits only
                const BlitResult r = executeBlit(*op.blit, m_mem);
                {  // the destination may be a zeta buffer: its ZCULL memory is stale
                    const BlitState& b = *op.blit;
                    const uint64_t rows = std::max(b.outY + b.outH, b.clipY + b.clipH);
                    m_raster->memoryWritten(b.dstLocation, b.dstOffset, rows * b.dstPitch);
                }
                if (!r.ok) setFault(FaultKind::kBadAddress, op.get, 0, "NV3089 blit: " + r.error);
                addCycles(timing::kCyclesPerClear + static_cast<uint64_t>(static_cast<double>(r.pixels) * 8 / timing::kBytesPerCycle));
                return;
            }
            case BackEndOp::Kind::kBackEndLabel:
            case BackEndOp::Kind::kTextureLabel:
                addCycles(timing::kCyclesPerLabelWrite);
                m_mem.labelAt(op.a).store(op.b, std::memory_order_release);
                bump(op.kind == BackEndOp::Kind::kBackEndLabel ? m_counters.backEndLabelWrites : m_counters.textureLabelWrites);
                if (m_cfg.observer)
                    m_cfg.observer->onLabelWrite(op.a / kLabelStride, op.b,
                                                 op.kind == BackEndOp::Kind::kBackEndLabel ? LabelWriter::kBackEnd
                                                                                           : LabelWriter::kTextureRead);
                if (m_trace && m_trace->enabled())
                    m_trace->instant("label " + std::to_string(op.a / kLabelStride) + " = " + hex(op.b), "rsx", m_trace->nowNs());
                return;
        }
    }

    void addCycles(uint64_t n) { m_counters.gpuCycles.fetch_add(n, std::memory_order_relaxed); }

    void rasterize(const BackEndOp& op) {
        DrawStats st;
        std::string error;
        if (!m_raster->draw(*op.state, m_mem, *m_cfg.programs, st, &error)) {
            setFault(FaultKind::kBadAddress, op.get, 0, "draw: " + error);
            return;
        }
        bump(m_counters.samplesPassed, st.samplesPassed);
        if (m_zpassEnabled) m_zpassCount += st.samplesPassed;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_SUM_##Rsx(bump(m_counters.name, st.name);)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
        if (op.state->zcullStats) {
            m_zcullStats.rejectedSamples += st.zcullRejected;
            m_zcullStats.pairsRejected += st.zcullPairsRejected;
            m_zcullStats.pairsTested += st.zcullPairsTested;
            m_zcullStats.samplesTested += st.samplesTested;
        }
        const uint64_t cycles = timing::drawCycles(st);
        addCycles(cycles);
        if (m_cfg.observer) {
            DrawCounters d;
            d.sequence = op.draw.sequence;
            d.primitive = op.draw.primitive;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Draw(CF_COUNTER_IF_##Observed(d.name = st.name;))
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
            d.gpuCycles = cycles;
            m_cfg.observer->onDraw(d);
        }
    }

    struct OpenDraw {
        bool open = false;
        DrawInfo info;
        std::vector<DrawRange> ranges;
        uint32_t minFirst = UINT32_MAX;
        uint32_t maxEnd = 0;
    };

    RsxConfig m_cfg;
    RsxMemory m_mem;
    cf::TraceRecorder* m_trace = nullptr;

    std::atomic<uint32_t> m_put{0}, m_get{0}, m_ref{0};
    AtomicCounters m_counters;

    // Front-end state (front-end thread only; read by the host only while idle).
    uint32_t m_fetch = 0;
    std::optional<uint32_t> m_callReturn;
    std::vector<uint32_t> m_regs;
    std::shared_ptr<std::vector<float>> m_constants;
    bool m_constantsShared = false;  // a queued draw holds m_constants (front-end thread only)
    std::unique_ptr<Rasterizer> m_raster;  // with RsxConfig::programs
    RasterIsa m_isa = RasterIsa::kSse2;    // the tile rasterizer's build in use
    std::vector<uint32_t> m_buf;
    uint32_t m_bufBase = 0;
    bool m_redirect = false, m_failed = false;
    uint32_t m_redirectTo = 0;
    uint64_t m_flowRun = 0;
    uint64_t m_batchMethodWords = 0, m_batchPackets = 0, m_batchNops = 0;
    Condition m_condition;
    OpenDraw m_draw;
    std::vector<DataRange> m_drawReads;
    uint64_t m_drawSequence = 0;

    // Back-end state (back-end thread, or the front end when it runs inline).
    bool m_zpassEnabled = false;
    uint64_t m_zpassCount = 0;
    struct ZcullStats {
        uint64_t rejectedSamples = 0, pairsRejected = 0, pairsTested = 0, samplesTested = 0;
    } m_zcullStats;

    // Shared state under m_mutex.
    mutable std::mutex m_mutex;
    std::condition_variable m_doorCv, m_workCv, m_doneCv;
    std::deque<BackEndOp> m_queue;
    std::vector<BackEndOp> m_pending;  // front end's batch, not yet handed over
    uint64_t m_pushed = 0, m_completed = 0;
    uint64_t m_issued = 0;   // ops the front end created (front-end thread)
    uint64_t m_retired = 0;  // ops the back end finished (back-end thread)
    bool m_frontIdle = false;
    bool m_backEndWaiting = false;
    std::atomic<bool> m_stop{false};
    std::atomic<bool> m_faulted{false};

    mutable std::mutex m_faultMutex;
    std::optional<Fault> m_fault;

    std::thread m_frontThread, m_backThread;
};

Rsx::Rsx(RsxConfig config) : m_impl(std::make_unique<Impl>(std::move(config))) {}
Rsx::~Rsx() = default;
RsxMemory& Rsx::memory() { return m_impl->memory(); }
const RsxMemory& Rsx::memory() const { return m_impl->memory(); }
const RsxConfig& Rsx::config() const { return m_impl->config(); }
void Rsx::setGetPut(uint32_t get, uint32_t put) { m_impl->setGetPut(get, put); }
void Rsx::setPut(uint32_t put) { m_impl->setPut(put); }
uint32_t Rsx::put() const { return m_impl->put(); }
uint32_t Rsx::get() const { return m_impl->get(); }
uint32_t Rsx::ref() const { return m_impl->ref(); }
WaitResult Rsx::waitIdle(std::chrono::milliseconds timeout) { return m_impl->waitIdle(timeout); }
bool Rsx::idle() const { return m_impl->idle(); }
std::optional<Fault> Rsx::fault() const { return m_impl->fault(); }
void Rsx::raiseHang(const std::string& message) { m_impl->raiseHang(message); }
RsxCounters Rsx::counters() const { return m_impl->counters(); }
RasterIsa Rsx::rasterIsa() const { return m_impl->rasterIsa(); }
uint64_t Rsx::gpuTimeNs() const { return m_impl->gpuTimeNs(); }
uint32_t Rsx::registerValue(uint32_t address) const { return m_impl->registerValue(address); }
float Rsx::transformConstant(uint32_t index, uint32_t component) const {
    return m_impl->transformConstant(index, component);
}

}  // namespace cf::gpu
