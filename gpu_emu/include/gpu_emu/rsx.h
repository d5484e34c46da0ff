// The emulated RSX: FIFO control (put/get/ref), the command processor and its back end.
//
// The RSX is an object (no global state): two can run in one process. It owns two threads:
//   front end  ("RSX FIFO")      fetches words while get != put, follows JUMP/CALL/RETURN, keeps
//                                the register file, executes the front-end methods (command
//                                labels, semaphore acquire, SET_REFERENCE's wait) and queues
//                                rendering work;
//   back end   ("RSX back end")  executes the queued work in order: draws, clears, report
//                                writes, back-end and texture-read labels.
// So a back-end label is written only after every earlier draw has completed, while a command
// label (NV406E_SEMAPHORE_RELEASE) is written as soon as the FIFO reaches it — the distinction the
// fence-guarded allocator relies on. With RsxConfig::backEndThread = false the back end runs
// inline on the front-end thread (same results, deterministic timing).
//
// The host (PPU/SPU code, tests) talks to it through memory() (uploads, labels, reports),
// setPut() to kick work, and get()/ref()/fault()/waitIdle() to observe it. Until the rasterizer
// exists, the number of samples a draw passes is supplied by RsxConfig::sampleCounter, which is
// what the occlusion-query reports count.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "common/trace.h"
#include "gpu_emu/counters.h"
#include "gpu_emu/memory.h"
#include "gpu_emu/programs.h"

namespace cf::gpu {

enum class FaultKind : uint8_t {
    kInvalidCommand,    // a word that is neither a method header nor a flow word
    kUnknownMethod,     // a header naming a register no method has
    kBadAddress,        // a (location, offset) outside memory, or a packet running off its region
    kBadJumpTarget,     // JUMP/CALL to an unmapped IO offset
    kNestedCall,        // CALL while a CALL is active (one level only)
    kReturnWithoutCall,
    kMisalignedLabel,   // semaphore offset not 16-byte aligned or outside the 4 KB area
    kInvalidArgument,   // a method argument the RSX cannot execute (bad enum, draw outside BEGIN/END…)
    kHang,              // the watchdog: a wait that did not end in time, or a JUMP loop
};
const char* faultKindName(FaultKind k);

struct Fault {
    FaultKind kind;
    uint32_t get;        // IO offset of the word that faulted
    uint32_t word;       // that word
    std::string message; // what and why, naming labels, values, methods
};

// What the back end knows of a draw when it executes it.
struct DrawInfo {
    uint32_t primitive = 0;     // CELL_GCM_PRIMITIVE_*
    uint32_t vertexCount = 0;   // summed over the draw's DRAW_ARRAYS / DRAW_INDEX_ARRAY words
    uint32_t firstVertex = 0;   // of the first range
    uint32_t ranges = 0;        // number of DRAW_* words
    bool indexed = false;
    bool inlineVertices = false;  // INLINE_ARRAY / ARRAY_ELEMENT*
    uint64_t sequence = 0;      // 0, 1, 2 … in stream order
};
using SampleCounter = std::function<uint64_t(const DrawInfo&)>;

enum class LabelWriter : uint8_t { kCommand, kBackEnd, kTextureRead };

// What one rasterized draw did (RsxObserver::onDraw); a pass's figures are sums of these or the
// difference of two RsxCounters snapshots.
struct DrawCounters {
    uint64_t sequence = 0;  // DrawInfo::sequence
    uint32_t primitive = 0;
    // counters.inc, Observed column.
#define CF_COUNTER_STRUCT DrawCounters
#define CF_COUNTER_SELECT(Draw, Observed, Rsx, Pass) CF_COUNTER_IF_##Observed
#include "gpu_emu/counter_struct.inc"
};

// Sees what the RSX reads and when labels land, for checkers that must not trust the fences
// (the allocator's block-reuse checker). Calls come from the RSX's threads, in each thread's
// program order; an observer synchronises itself. Keep them cheap: they run on the hot path.
class RsxObserver {
public:
    virtual ~RsxObserver() = default;
    // The front end fetched [ioOffset, ioOffset + bytes) of IO space (before executing it).
    virtual void onFetch(uint32_t /*ioOffset*/, uint32_t /*bytes*/) {}
    // The same event with the number of back-end operations the front end had queued before this
    // batch (draws, clears, blits, reports, back-end labels: every op, counted from 0). A checker
    // that must know when the back end is done with what the front end read pairs it with
    // onRetire. The default forwards to onFetch.
    virtual void onFetchBatch(uint32_t ioOffset, uint32_t bytes, uint64_t /*opsIssued*/) { onFetch(ioOffset, bytes); }
    // The back end read [offset, offset + bytes) at `location` for a draw: vertex and index data,
    // and the fragment program's descriptor with its constants (read at draw time, after the
    // front end may have left the memory the draw's commands came from).
    virtual void onRead(Location /*location*/, uint32_t /*offset*/, uint32_t /*bytes*/) {}
    // The back end finished its first `opsRetired` operations (back-end thread, after each op).
    virtual void onRetire(uint64_t /*opsRetired*/) {}
    // A label was written (after the write is visible to other threads).
    virtual void onLabelWrite(uint32_t /*index*/, uint32_t /*value*/, LabelWriter /*writer*/) {}
    // A draw finished rasterizing (back-end thread; not called for skipped draws or in the
    // modelled-GPU mode).
    virtual void onDraw(const DrawCounters& /*counters*/) {}
};

// How SET_RENDER_ENABLE's condition is evaluated (docs/GPU_EMU.md "Conditional rendering").
enum class ConditionalEvaluation : uint8_t {
    kInOrder,   // by the back end when it reaches the draw: every earlier GET_REPORT has landed
    kFrontEnd,  // by the front end when it reaches the draw, reading report memory as it is then
};

enum class RasterPath : uint8_t { kAuto, kGeneralOnly };
// The instruction set of the tile rasterizer's build: kAuto is AVX2 when the CPU has it, else
// SSE2 (the x86-64 baseline). Every build writes the same bits; forcing one is a test hook
// (kAvx2 on a CPU without AVX2 runs SSE2: Rsx::rasterIsa() says which runs).
enum class RasterIsa : uint8_t { kAuto, kSse2, kAvx2 };

struct RsxConfig {
    size_t localMemoryBytes = size_t{256} << 20;
    std::chrono::milliseconds watchdog{2000};  // a wait longer than this is a kHang fault
    bool backEndThread = true;
    ConditionalEvaluation conditional = ConditionalEvaluation::kInOrder;
    SampleCounter sampleCounter;    // samples passed by a draw; none when empty
    cf::TraceRecorder* trace = nullptr;
    RsxObserver* observer = nullptr;  // must outlive the Rsx
    // The shader programs. With a registry, draws and clears are rasterized into memory; without
    // one the RSX only counts them (samples come from sampleCounter): the modelled-GPU mode.
    const ProgramRegistry* programs = nullptr;  // must outlive the Rsx
    uint32_t rasterThreads = 0;                 // tile threads; 0 = one per host core
    // ZCULL (docs/GPU_EMU.md "ZCULL"): coarse per-block depth/stencil rejection before per-sample
    // work. Images are the same bits either way; off, no ZCULL memory is kept and nothing is
    // rejected early (the counters and the timing model then show the per-sample cost).
    bool zcull = true;
    // Which tile rasterizer runs a draw: kAuto picks the SIMD path whenever it applies,
    // kGeneralOnly sends every draw down the general per-sample path (a test hook: both write the
    // same bits).
    RasterPath rasterPath = RasterPath::kAuto;
    RasterIsa rasterIsa = RasterIsa::kAuto;
    std::string name = "RSX";       // thread and trace names
};

// Everything the RSX counted since it was created (counters.inc, Rsx column). The rasterizer's
// figures are zero in the modelled-GPU mode; the *Ns fields are host nanoseconds.
struct RsxCounters {
#define CF_COUNTER_STRUCT RsxCounters
#define CF_COUNTER_SELECT(Draw, Observed, Rsx, Pass) CF_COUNTER_IF_##Rsx
#include "gpu_emu/counter_struct.inc"
};

enum class WaitResult : uint8_t { kIdle, kFaulted, kTimeout };

class Rsx {
public:
    static constexpr double kClockHz = 500e6;

    explicit Rsx(RsxConfig config = {});
    ~Rsx();
    Rsx(const Rsx&) = delete;
    Rsx& operator=(const Rsx&) = delete;

    RsxMemory& memory();
    const RsxMemory& memory() const;
    const RsxConfig& config() const;

    // FIFO control. Offsets are IO offsets (4-byte aligned; low bits are masked as PUT is).
    // setGetPut() places the FIFO (as cellGcmInit does); call it only while the RSX is idle.
    void setGetPut(uint32_t get, uint32_t put);
    // Advances put (release): the RSX fetches everything before it. Any thread.
    void setPut(uint32_t put);
    uint32_t put() const;
    uint32_t get() const;   // published after the words before it were consumed
    uint32_t ref() const;

    // Blocks until the FIFO reached put and the back end drained (kIdle), the RSX faulted
    // (kFaulted), or `timeout` passed (kTimeout). Does not burn a core.
    WaitResult waitIdle(std::chrono::milliseconds timeout);
    bool idle() const;

    std::optional<Fault> fault() const;
    // Stops the FIFO with a kHang fault from outside (a host-side timeout); no effect when the
    // RSX has already faulted.
    void raiseHang(const std::string& message);

    RsxCounters counters() const;
    // The tile rasterizer's build in use: kSse2 or kAvx2 (kSse2 without a rasterizer).
    RasterIsa rasterIsa() const;
    // The timing model's clock in ns (report timestamps use it).
    uint64_t gpuTimeNs() const;

    // The register file as the command processor left it (raw words, by register address).
    uint32_t registerValue(uint32_t address) const;
    float transformConstant(uint32_t index, uint32_t component) const;

private:
    class Impl;
    std::unique_ptr<Impl> m_impl;
};

// The value to put in a BACK_END_WRITE_SEMAPHORE_RELEASE so the label ends up holding `label`:
// the RSX swaps bytes 0 and 2 of that method's argument when it writes it (PSL1GHT pre-swaps the
// same way). The swap is its own inverse.
constexpr uint32_t backEndSemaphoreValue(uint32_t label) {
    return (label & 0xFF00FF00u) | ((label & 0xFFu) << 16) | ((label >> 16) & 0xFFu);
}

}  // namespace cf::gpu
