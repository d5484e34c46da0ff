// The RSX's implementation, shared by its four files (docs/GPU_EMU.md "Source files"):
//
//   rsx.cpp             construction, reset state, the host API (FIFO control, waits, faults)
//   front_end.cpp       fetch, flow control (JUMP/CALL/RETURN), spins and semaphore waits, the
//                       watchdog, decoding into the register file
//   method_handlers.cpp the method-handler table: every method whose write does more than set a
//                       register, with its handler (validation, command labels, draw assembly…)
//   back_end.cpp        the op queue and its hand-over, the back-end thread, reports, labels,
//                       conditional rendering, draws and clears
//
// One object, Rsx::Impl, holds the state; each file defines its part of the member functions.
// Which thread may touch which member is said where the members are declared.
#pragma once

#include <pthread.h>

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "blit.h"
#include "cmdbuf/decoder.h"
#include "cmdbuf/method.h"
#include "draw_state.h"
#include "gpu_emu/rsx.h"
#include "rasterizer.h"
#include "timing_model.h"

namespace cf::gpu {
namespace detail {

namespace g = cmdbuf::gcm;

// Enough for the longest packet (2047 data words + header) plus the words after it.
inline constexpr size_t kPrefetchWords = 4096;
// flushOps' `at` when the front end hands over on going idle: no word of a fetch batch to name.
inline constexpr size_t kAtFetch = SIZE_MAX;
// Flow words in a row without a single method word: a JUMP loop that can never make progress.
inline constexpr uint64_t kMaxFlowRun = uint64_t{1} << 20;

inline uint32_t regAddr(cmdbuf::Method m, uint32_t index = 0) { return cmdbuf::methodInfo(m).address(index); }

std::string hex(uint32_t v);
uint64_t nowNs();
void nameThisThread(const std::string& name);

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

// One unit of back-end work, in stream order.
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

// The draw between SET_BEGIN_END(primitive) and SET_BEGIN_END(END).
struct OpenDraw {
    bool open = false;
    DrawInfo info;
    std::vector<DrawRange> ranges;
    uint32_t minFirst = UINT32_MAX;
    uint32_t maxEnd = 0;
};

}  // namespace detail

class Rsx::Impl : public cmdbuf::DecoderVisitor {
public:
    using Method = cmdbuf::Method;
    using BackEndOp = detail::BackEndOp;
    using Condition = detail::Condition;

    // What a method's write does beyond setting its register (method_handlers.cpp): returns
    // false on a fault or when the front end must stop.
    using Handler = bool (Impl::*)(size_t at, const cmdbuf::MethodCall& c);
    // The method-handler table, indexed by Method: null for a plain register write.
    static const std::array<Handler, cmdbuf::kMethodCount> kHandlers;
    static bool hasSideEffect(Method m) { return kHandlers[static_cast<size_t>(m)] != nullptr; }

    explicit Impl(RsxConfig cfg);
    ~Impl();

    // ---- host API (rsx.cpp) ---------------------------------------------------------------
    RsxMemory& memory() { return m_mem; }
    const RsxConfig& config() const { return m_cfg; }
    void setGetPut(uint32_t get, uint32_t put);
    void setPut(uint32_t put);
    uint32_t put() const { return m_put.load(std::memory_order_acquire); }
    uint32_t get() const { return m_get.load(std::memory_order_acquire); }
    uint32_t ref() const { return m_ref.load(std::memory_order_acquire); }
    bool idle() const;
    WaitResult waitIdle(std::chrono::milliseconds timeout);
    std::optional<Fault> fault() const;
    void raiseHang(const std::string& message) { setFault(FaultKind::kHang, m_get.load(), 0, message); }
    RasterIsa rasterIsa() const { return m_isa; }
    RsxCounters counters() const { return m_counters.load(); }
    uint64_t gpuTimeNs() const { return m_counters.gpuCycles.load(std::memory_order_relaxed) * timing::kNsPerCycle; }
    uint32_t registerValue(uint32_t address) const { return m_regs[(address & 0xFFFCu) >> 2]; }
    float transformConstant(uint32_t index, uint32_t component) const;

    // ---- decoder visitor (front-end thread; front_end.cpp) --------------------------------
    void onNop(size_t, uint32_t) { ++m_batchNops; }
    void onPacket(size_t, const cmdbuf::PacketHeader& h) {
        ++m_batchPackets;
        m_batchMethodWords += h.count;
        m_flowRun = 0;
    }
    bool onMethod(size_t at, const cmdbuf::MethodCall& c) {
        m_regs[c.address >> 2] = c.value;
        const Handler h = kHandlers[static_cast<size_t>(c.method)];
        return h == nullptr || (this->*h)(at, c);
    }
    bool onUnknownMethod(size_t at, uint32_t address, uint32_t value);
    void onInvalid(size_t at, uint32_t word);
    void onJump(size_t at, uint32_t target, bool newStyle);
    void onCall(size_t at, uint32_t target);
    void onReturn(size_t at);

private:
    // ---- rsx.cpp ----------------------------------------------------------------------------
    void setResetState();
    bool idleLocked() const;
    // Records the first fault; the FIFO stops consuming. Callable from any thread.
    void setFault(FaultKind kind, uint32_t get, uint32_t word, const std::string& message);

    // ---- front end (front_end.cpp) ----------------------------------------------------------
    uint32_t addressOf(size_t at) const { return m_bufBase + static_cast<uint32_t>(at * 4); }
    void redirect(uint32_t target) {
        m_redirect = true;
        m_redirectTo = target;
    }
    bool countFlow(size_t at);
    bool fail(FaultKind kind, size_t at, const std::string& message);
    bool stopping() const { return m_stop.load(std::memory_order_relaxed) || m_faulted.load(std::memory_order_relaxed); }
    void frontEndLoop();
    void runBatch(uint32_t put);
    void flush(size_t words, uint64_t flowWords);
    void waitForRestOfPacket(size_t at, uint32_t put);
    bool spinOnSelfJump(uint32_t address, uint32_t word);
    bool acquire(size_t at, uint32_t offset, uint32_t value);
    bool drain(size_t at, const char* why);

    // ---- method handlers (method_handlers.cpp) ----------------------------------------------
    static constexpr std::array<Handler, cmdbuf::kMethodCount> buildHandlerTable();
    uint32_t reg(Method m, uint32_t index = 0) const { return m_regs[detail::regAddr(m, index) >> 2]; }
    bool checkLabelOffset(size_t at, Method m, uint32_t offset);
    Location reportLocation() const;
    bool validReport(Location loc, uint32_t offset);
    std::shared_ptr<DrawState> snapshot();
    Condition condition();
    uint64_t clearBytes(uint32_t mask) const;
    bool beginEnd(size_t at, uint32_t primitive);
    bool validateArrays(size_t at);
    // The handlers.
    bool setReference(size_t at, const cmdbuf::MethodCall& c);
    bool contextDmaSemaphore(size_t at, const cmdbuf::MethodCall& c);
    bool contextDmaReport(size_t at, const cmdbuf::MethodCall& c);
    bool semaphoreOffset(size_t at, const cmdbuf::MethodCall& c);
    bool semaphoreAcquire(size_t at, const cmdbuf::MethodCall& c);
    bool commandLabel(size_t at, const cmdbuf::MethodCall& c);
    bool backEndLabel(size_t at, const cmdbuf::MethodCall& c);
    bool zpassEnable(size_t at, const cmdbuf::MethodCall& c);
    bool clearReport(size_t at, const cmdbuf::MethodCall& c);
    bool getReport(size_t at, const cmdbuf::MethodCall& c);
    bool renderEnable(size_t at, const cmdbuf::MethodCall& c);
    bool setBeginEnd(size_t at, const cmdbuf::MethodCall& c);
    bool drawRange(size_t at, const cmdbuf::MethodCall& c);
    bool inlineVertices(size_t at, const cmdbuf::MethodCall& c);
    bool clearSurface(size_t at, const cmdbuf::MethodCall& c);
    bool loadTransformConstant(size_t at, const cmdbuf::MethodCall& c);
    bool indexArrayDma(size_t at, const cmdbuf::MethodCall& c);
    bool waitForIdle(size_t at, const cmdbuf::MethodCall& c);
    bool invalidateZcull(size_t at, const cmdbuf::MethodCall& c);
    bool imageIn(size_t at, const cmdbuf::MethodCall& c);

    // ---- back end (back_end.cpp) ------------------------------------------------------------
    bool backEndIdle();
    bool push(size_t at, BackEndOp&& op);
    bool handOverIfDue(size_t at, size_t words);
    bool flushOps(size_t at);
    void backEndLoop();
    uint32_t reportValue(Location loc, uint32_t offset) const;
    bool passes(const Condition& c) const;
    void retireOp(const BackEndOp& op);
    void reportProgramRead(const BackEndOp& op);
    void executeOp(const BackEndOp& op);
    void addCycles(uint64_t n) { m_counters.gpuCycles.fetch_add(n, std::memory_order_relaxed); }
    void rasterize(const BackEndOp& op);

    RsxConfig m_cfg;
    RsxMemory m_mem;
    cf::TraceRecorder* m_trace = nullptr;

    std::atomic<uint32_t> m_put{0}, m_get{0}, m_ref{0};
    detail::AtomicCounters m_counters;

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
    detail::OpenDraw m_draw;
    std::vector<detail::DataRange> m_drawReads;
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
    std::vector<BackEndOp> m_pending;  // front end's batch, not yet handed over (front-end thread)
    size_t m_pendingHeavy = 0;         // draws, clears, blits in m_pending (front-end thread)
    size_t m_pendingWords = 0;         // words consumed since m_pending began (front-end thread)
    uint64_t m_pushed = 0, m_completed = 0;
    uint64_t m_issued = 0;   // ops the front end created (front-end thread)
    uint64_t m_retired = 0;  // ops the back end finished (back-end thread)
    bool m_frontIdle = false;
    bool m_backEndAsleep = false;  // on m_workCv (back_end.cpp "The wake-up handshake")
    std::atomic<bool> m_stop{false};
    std::atomic<bool> m_faulted{false};

    mutable std::mutex m_faultMutex;
    std::optional<Fault> m_fault;

    std::thread m_frontThread, m_backThread;
};

}  // namespace cf::gpu
