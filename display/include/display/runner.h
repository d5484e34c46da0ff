// The display-list runner: the one implementation of how a frame reaches the RSX (DESIGN.md
// "Threads of a frame"; docs/ALLOCATOR.md). `cellframe render`, `stress` and `bench alloc` all
// run through it, so the protocol the reuse checker proves is the protocol the product runs.
//
// Per frame the PPU writes the frame's main list into one of two halves of main memory:
//   a command label marking the frame's start (labels::kFrameStart = frame + 1),
//   per display-list job a slot — a JUMP to itself —, kSyncWords for the allocator's list
//     epilogue, and a command label counting consumed sub-lists (labels::kSlotsConsumed),
//   the strategy's frame end, a back-end label marking the frame done (labels::kFrameDone),
//   and either the end of the stream (per-frame kick: put) or a JUMP to itself that the next
//   frame patches into a JUMP to its own main list (chained frames).
// The RSX is kicked at once and spins on the first slot. SPU jobs — started strictly in slot
// order, finishing in any order — write their sub-lists through alloc::SubListWriter, which
// streams them chunk by chunk and links them into their slots. The frame's command order is the
// order of the slots, so the frame is bit-identical for any SPU count and any timing.
//
// Progress (docs/ALLOCATOR.md "Progress"): jobs start in slot order, each finished sub-list is
// reported to the allocator (CommandAllocator::listFinished), and fenced blocks keep a reserve only
// the oldest unfinished sub-list may claim; a streamed sub-list needs at most two chunks at once.
// So no block count ≥ 2 and no list length can deadlock, and the PPU needs no window for safety
// (RunnerConfig::window only bounds how far ahead lists are written).
//
// Threads: construct, runFrame/runChained and the accessors from one thread (the PPU).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "allocator/allocator.h"
#include "allocator/checker.h"
#include "common/error.h"
#include "common/trace.h"
#include "gpu_emu/rsx.h"
#include "jobs/job.h"

namespace cf::display {

// IO offsets from here up are the caller's to map (gpu::RsxMemory::mapMainMemory, before the first
// frame): the runner's main lists take the first MiB and its allocator's region follows (at most
// 184 MiB of fenced blocks), main-memory reports sit at gpu::kMainReportIoBase (224 MiB).
inline constexpr uint32_t kCallerIo = 0x10000000;

// A display-list job: writes one sub-list. Runs on an SPU thread; `spu` is its index.
struct ListJob {
    std::string name;
    std::function<Status(alloc::SubListWriter& w, int spu)> write;
};

// Random delays for stress runs: they change timing, never content.
struct TimingNoise {
    uint64_t seed = 1;
    uint32_t maxJobDelayUs = 0;  // busy delay at the start of a job, uniform in [0, max]
    uint32_t maxRsxDelayUs = 0;  // delay of the RSX front end before a fetch batch
    uint32_t rsxDelayEvery = 4;  // one batch in this many is delayed
};

struct RunnerConfig {
    int spus = 6;
    // The strategy and its parameters (kind, blockBytes, blockCount, poison, inject, injectEvery,
    // failWhenFull, measureClaims). The runner sets ioBase, the labels, the listener and the
    // watchdog; regionBytes 0 = max(blockBytes · blockCount, 8 MiB) for the ring and double buffer.
    alloc::AllocatorConfig alloc;
    size_t localMemoryBytes = size_t{256} << 20;
    uint32_t rasterThreads = 0;      // 0 = one per host core
    uint32_t watchdogMs = 20000;     // RSX watchdog and the runner's own waits
    bool zcull = true;               // the RSX's ZCULL (gpu::RsxConfig::zcull)
    const gpu::ProgramRegistry* programs = nullptr;  // null: the modelled-GPU mode
    gpu::RsxObserver* observer = nullptr;            // the caller's; every event is forwarded
    TraceRecorder* trace = nullptr;
    bool checkReuse = false;         // the independent reuse checker on every claim and RSX read
    TimingNoise noise;
    bool paceRsx = false;            // the RSX consumes no faster than its timing model's clock
    bool hashStream = false;         // hash the executed rendering commands (streamHash())
    uint32_t window = 0;             // at most this many sub-lists written ahead of the RSX (0: no limit)
};

// What one frame's lists cost (per-frame kick).
struct FrameListStats {
    uint64_t commandBytes = 0;   // main list + sub-lists, including embedded data
    uint64_t dataBytes = 0;      // of which per-frame GPU data (descriptors) in the blocks
    uint64_t chunks = 0;         // chunks (blocks) the sub-lists used
    uint64_t blocksUsed = 0;     // distinct blocks claimed (fenced blocks)
    uint64_t starvationNs = 0;   // RSX spinning on unlinked slots and chunk tails this frame
    uint64_t stallNs = 0;        // SPUs waiting for memory this frame
    uint64_t ppuWaitNs = 0;      // the PPU holding jobs back (window, main-list half)
    double seconds = 0;          // kick to RSX idle
};

// A chained run (stress, bench alloc): frames back to back, the PPU ahead of the RSX.
struct ChainedResult {
    uint64_t frames = 0;
    double seconds = 0;
    alloc::AllocatorStats alloc;
    uint64_t faults = 0;
    std::string faultMessage;
    uint64_t listFailures = 0;          // sub-lists that failed (got no memory, or their job failed)
    std::string firstListFailure;
    uint64_t starvationNs = 0;
    uint64_t rsxBusyNs = 0;             // wall time the run kept the RSX
    uint64_t maxFrameStallNs = 0;       // the worst frame's CPU stall (claims + frame and window waits)
    double meanFrameLatency = 0;        // frames the PPU ran ahead of the RSX
    uint64_t maxFrameLatency = 0;
    std::vector<uint64_t> memorySamples; // bytes in use, sampled at each frame start
};

// The checker's findings (RunnerConfig::checkReuse).
struct ReuseReport {
    bool enabled = false;
    uint64_t claimsChecked = 0;  // claims the checker saw (blocks_checked)
    uint64_t readsChecked = 0;   // back-end reads of command memory it checked
    uint64_t chunksRead = 0;     // times the RSX entered a claimed chunk
    uint64_t violations = 0;
    std::vector<alloc::Violation> first;
};

class DisplayRunner {
public:
    explicit DisplayRunner(const RunnerConfig& config);
    ~DisplayRunner();
    DisplayRunner(const DisplayRunner&) = delete;
    DisplayRunner& operator=(const DisplayRunner&) = delete;

    gpu::Rsx& rsx();
    const alloc::CommandAllocator& allocator() const;
    const RunnerConfig& config() const;

    // Per-frame kick: runs one frame (one slot per job, in this order) and returns once the RSX is
    // idle. An RSX fault is an Error with ExitCode::kGpuFault; a job's error keeps its code
    // (kCheckFailed when a list got no memory).
    //
    // `afterLists`: SPU jobs of the frame that write no display list (the SPU half of an RSX ↔ SPU
    // handoff, docs/RENDERER.md "Post chain: film grain on the SPUs"). They start only once every
    // display-list job of the frame has finished — every list written, linked and closed — so
    // they may wait for a label the RSX writes later in the frame, and the RSX may wait (a
    // SEMAPHORE_ACQUIRE) for a label they write: the RSX then needs no SPU to reach its part,
    // and no list job ever waits for them, whatever the SPU count. A failed one stops the RSX
    // (its acquire would otherwise wait out the watchdog) and is the frame's error (kGpuFault).
    Result<FrameListStats> runFrame(const std::vector<ListJob>& jobs, std::span<const jobs::JobDesc> afterLists = {});

    // Chained frames until `frames` frames (0: until `seconds` passed): frame f's jobs come from
    // source(f). Failures are counted in the result, not returned (stress reports them).
    using FrameSource = std::function<std::vector<ListJob>(uint64_t frame)>;
    ChainedResult runChained(uint64_t frames, double seconds, const FrameSource& source);

    ReuseReport reuseReport() const;
    size_t peakCommandMemory() const;   // the allocator's figure over the run
    uint64_t streamHash() const;        // with hashStream
    uint64_t streamCommands() const;

private:
    class Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace cf::display
