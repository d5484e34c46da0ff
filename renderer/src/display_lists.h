// How a frame reaches the RSX: the PPU writes the frame's main list — one slot per display-list
// job, each a JUMP to itself — and kicks the FIFO at once; SPU jobs write their sub-lists into the
// allocator's memory (Killzone 2's fence-guarded blocks by default) out of order, and each patches
// its slot into a CALL of its sub-list when it is complete. The RSX consumes concurrently,
// spinning on slots not yet patched (starvation). The order of the frame's commands is the order
// of the slots, so what the RSX executes does not depend on the SPU count or on job timing.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "allocator/allocator.h"
#include "common/error.h"
#include "common/trace.h"
#include "gpu_emu/rsx.h"

namespace cf::render {

// A display-list job: writes one sub-list. Runs on an SPU thread; `spu` is its index.
struct ListJob {
    std::string name;
    std::function<Status(alloc::SubListWriter& w, int spu)> write;
};

struct DisplayListConfig {
    int spus = 6;
    alloc::StrategyKind allocator = alloc::StrategyKind::kFencedBlocks;
    uint32_t blockBytes = 4 << 10;   // fenced blocks: block size; ring/double: chunk size
    uint32_t blockCount = 184;       // fenced blocks (labels 72 … 255)
    size_t localMemoryBytes = size_t{256} << 20;
    uint32_t rasterThreads = 0;      // 0 = one per host core
    uint32_t watchdogMs = 20000;
    const gpu::ProgramRegistry* programs = nullptr;
    gpu::RsxObserver* observer = nullptr;
    TraceRecorder* trace = nullptr;
};

// What one frame's lists cost.
struct ListFrameStats {
    uint64_t commandBytes = 0;   // main list + sub-lists, including embedded data
    uint64_t dataBytes = 0;      // of which per-frame GPU data (descriptors) in the blocks
    uint64_t chunks = 0;         // blocks (chunks) the sub-lists used
    uint64_t blocksUsed = 0;     // distinct blocks claimed (fenced blocks)
    uint64_t starvationNs = 0;   // RSX spinning on unpatched slots this frame
    uint64_t stallNs = 0;        // SPUs waiting for memory this frame
    uint64_t ppuWaitNs = 0;      // the PPU holding jobs back until the RSX consumed earlier lists
    double seconds = 0;          // kick to RSX idle
};

class DisplayListRunner {
public:
    explicit DisplayListRunner(const DisplayListConfig& config);
    ~DisplayListRunner();
    DisplayListRunner(const DisplayListRunner&) = delete;
    DisplayListRunner& operator=(const DisplayListRunner&) = delete;

    gpu::Rsx& rsx();
    const alloc::CommandAllocator& allocator() const;
    int spus() const;

    // Runs frame `frame`: one slot per job, in this order; returns once the RSX is idle. An RSX
    // fault is an Error with ExitCode::kGpuFault; a list that got no memory, kCheckFailed.
    Result<ListFrameStats> runFrame(uint64_t frame, const std::vector<ListJob>& jobs);

    // Peak command memory over the run (the allocator's figure).
    size_t peakCommandMemory() const;

private:
    class Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace cf::render
