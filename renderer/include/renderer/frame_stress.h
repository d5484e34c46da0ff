// Stress of the product's own frame (`cellframe stress --workload frame`): the renderer's
// display-list jobs rendered again and again under random SPU and RSX delays, with the reuse
// checker and block poisoning on, for any allocator. Every frame must come out bit-identical to
// the first: a frame that differs is a violation, reported with the G-buffer layers and the
// pixel rectangle that differ (docs/ALLOCATOR.md "Stress").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "renderer/frame.h"
#include "renderer/scene.h"

namespace cf::render {

struct FrameStressOptions {
    RenderOptions render;       // checkReuse, noise and inject are set from the fields below
    double seconds = 10.0;
    uint64_t maxFrames = 0;     // stop after this many frames (0: after `seconds`)
    uint64_t seed = 1;          // timing noise
    uint32_t maxJobDelayUs = 40, maxRsxDelayUs = 40;
};

struct FrameStressResult {
    uint64_t frames = 0;
    double seconds = 0;
    uint64_t firstImageHash = 0, firstGbufferHash = 0;
    uint64_t differingFrames = 0;
    std::string firstDifference;   // which frame, which layers, which pixels
    uint64_t claimsChecked = 0, readsChecked = 0, violations = 0;
    std::string firstViolation;
    uint64_t blocksClaimed = 0, blocksReused = 0;
    bool failed = false;           // a frame failed (its error below)
    Error error{"", "", ""};
};

FrameStressResult runFrameStress(const Scene& scene, const Camera& camera, const FrameStressOptions& options);

}  // namespace cf::render
