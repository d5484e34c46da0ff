// The label map: every user label (64–255, PS3-FACTS "Synchronisation") the frame's command
// stream uses, in one place. A label is 16 bytes of the RSX's label area; libgcm's label i is
// offset 0x10·i. Two users of one label would silently corrupt each other's fences, so the ranges
// are checked against each other at compile time.
#pragma once

#include <array>
#include <cstdint>

#include "allocator/fence.h"

namespace cf::display::labels {

// The frame the RSX started (command label, frame + 1): the PPU's view of how far the RSX is.
inline constexpr uint32_t kFrameStart = 64;
// Sub-lists the RSX has finished (command label after each slot, sequence + 1): the PPU's window.
inline constexpr uint32_t kSlotsConsumed = 65;
// The renderer's pass-end label (back-end label, one write per pass): when each pass ended.
inline constexpr uint32_t kPassEnd = 66;
// The frame's last back-end work is done (back-end label, frame + 1).
inline constexpr uint32_t kFrameDone = 67;
// The RSX ↔ SPU handoff of the film grain (docs/RENDERER.md "Post chain: film grain on the SPUs"),
// both holding the frame's handoff ticket (1, 2, … per renderer): the RSX's copy of the LDR image
// into main memory is done (back-end label, the SPU tile jobs wait for it), and the SPUs' last tile
// is back in main memory (written by the last tile job to finish; the RSX's SEMAPHORE_ACQUIRE
// waits for it before it reads the image back).
inline constexpr uint32_t kGrainCopied = 68;
inline constexpr uint32_t kGrainDone = 69;
// The ring's and the double buffer's frame fence (back-end label, frame + 1).
inline constexpr uint32_t kFrameFence = 70;
// Fenced blocks: block i's fence is label kFirstBlock + i.
inline constexpr uint32_t kFirstBlock = 72;
inline constexpr uint32_t kMaxBlocks = alloc::kLabelCount - kFirstBlock;  // 184

struct Range {
    uint32_t first, count;
};
inline constexpr std::array<Range, 8> kRanges{{{kFrameStart, 1},
                                               {kSlotsConsumed, 1},
                                               {kPassEnd, 1},
                                               {kFrameDone, 1},
                                               {kGrainCopied, 1},
                                               {kGrainDone, 1},
                                               {kFrameFence, 1},
                                               {kFirstBlock, kMaxBlocks}}};

constexpr bool rangesAreDisjointUserLabels() {
    for (size_t i = 0; i < kRanges.size(); ++i) {
        if (kRanges[i].first < alloc::kFirstUserLabel || kRanges[i].first + kRanges[i].count > alloc::kLabelCount) return false;
        for (size_t j = i + 1; j < kRanges.size(); ++j)
            if (kRanges[i].first < kRanges[j].first + kRanges[j].count && kRanges[j].first < kRanges[i].first + kRanges[i].count)
                return false;
    }
    return true;
}
static_assert(rangesAreDisjointUserLabels(), "two users share a label, or a label is outside the user range 64-255");

}  // namespace cf::display::labels
