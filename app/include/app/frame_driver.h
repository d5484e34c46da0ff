// The frame driver: PPU, SPU jobs and the emulated RSX running the out-of-order display-list
// protocol of DESIGN.md "Threads of a frame" over one of the allocator's strategies.
//
// Per frame the PPU writes a main list (a command label marking the frame's start, one slot per
// display-list job — a JUMP to itself, four words for the allocator's list epilogue, a command
// label counting consumed slots —, the strategy's frame end, and a JUMP-to-self slot that the next
// frame patches into a JUMP to its main list). Main lists are double-buffered. SPU jobs write
// sub-lists with alloc::SubListWriter, write the epilogue after their slot, then patch the slot
// into a CALL with a release store. The RSX consumes concurrently.
//
// This is glue: it links gpu_emu, jobs and the allocator, which may not see each other.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "allocator/allocator.h"
#include "allocator/checker.h"

namespace cf::app {

struct FrameRunConfig {
    alloc::AllocatorConfig alloc;       // ioBase and listener are set by the driver
    int spus = 6;
    uint32_t jobsPerFrame = 16;
    uint32_t minGroups = 2, maxGroups = 48;  // command groups per sub-list (each ≤ 39 words)
    uint64_t seed = 1;                  // the frame's content
    uint64_t timingSeed = 1;            // job and RSX delays (not content)
    uint64_t frames = 0;                // stop after this many frames (0: after `seconds`)
    double seconds = 1.0;
    uint32_t maxJobDelayUs = 0;         // random busy delay at the start of each job
    uint32_t maxRsxDelayUs = 0;         // random delay of the RSX front end before a fetch batch
    uint32_t rsxDelayEvery = 4;         // one batch in this many is delayed
    bool paceRsx = false;               // the RSX consumes no faster than its timing model's clock
    bool checker = false;               // run the reuse checker (fenced blocks only)
    bool hashStream = false;            // hash the executed command sequence
    uint32_t window = 0;                // sub-lists in flight (0: derived from the memory)
    uint32_t watchdogMs = 1000;         // RSX watchdog and host-side waits
};

struct FrameRunResult {
    uint64_t frames = 0;
    double seconds = 0;
    alloc::AllocatorStats alloc;
    uint64_t violations = 0;
    std::vector<alloc::Violation> firstViolations;
    uint64_t blocksRead = 0;
    uint64_t faults = 0;
    std::string faultMessage;
    uint64_t listFailures = 0;          // sub-lists that could not get memory (their slot became a NOP)
    std::string firstListFailure;
    uint64_t starvationNs = 0;          // RSX spinning on unpatched slots
    uint64_t rsxBusyNs = 0;             // wall time the run kept the RSX
    uint64_t maxFrameStallNs = 0;       // the worst frame's CPU stall (claims + frame and window waits)
    double meanFrameLatency = 0;        // frames the PPU ran ahead of the RSX
    uint64_t maxFrameLatency = 0;
    std::vector<uint64_t> memorySamples; // bytes in use, sampled at each frame start
    uint64_t streamHash = 0;            // with hashStream
    uint64_t streamCommands = 0;
};

// Runs frames until config.frames or config.seconds. CHECKs the configuration's invariants
// (the CLI validates user input before).
FrameRunResult runFrames(const FrameRunConfig& config);

}  // namespace cf::app
