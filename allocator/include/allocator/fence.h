// Fence labels as the allocator sees them: a small interface over the RSX label area.
//
// The allocator may not depend on gpu_emu (DESIGN.md "Modules"), so it declares what it needs
// of the labels and the glue that owns an RSX implements it over RsxMemory's atomics. A block's
// fence is one user label (64–255, PS3-FACTS "Synchronisation"); the RSX back end writes it when a
// NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE executes, i.e. after every earlier draw completed.
#pragma once

#include <cstdint>

namespace cf::alloc {

class FenceLabels {
public:
    virtual ~FenceLabels() = default;
    // Label `index` (0..255). Loads acquire, stores release, the exchange is acq_rel: a claimer
    // that sees a fence the RSX wrote also sees that the RSX is done with what preceded it.
    virtual uint32_t load(uint32_t index) const = 0;
    virtual void store(uint32_t index, uint32_t value) = 0;
    virtual bool compareExchange(uint32_t index, uint32_t& expected, uint32_t desired) = 0;
};

inline constexpr uint32_t kFirstUserLabel = 64;
inline constexpr uint32_t kLabelCount = 256;
inline constexpr uint32_t kLabelStride = 16;

// The RSX swaps bytes 0 and 2 of a BACK_END_WRITE_SEMAPHORE_RELEASE argument when it writes the
// label (PS3-FACTS "Synchronisation"; PSL1GHT pre-swaps). The swap is its own inverse.
constexpr uint32_t backEndArgument(uint32_t label) {
    return (label & 0xFF00FF00u) | ((label & 0xFFu) << 16) | ((label >> 16) & 0xFFu);
}

// Block fence values. "Free" is written by the RSX (a fence command), "busy" by the claimer's
// compare-and-swap (the seed's "SPU atomically resets the fence value").
inline constexpr uint32_t kFenceFree = 0x0F4EE000u;
inline constexpr uint32_t kFenceBusy = 0x0B5B5000u;

}  // namespace cf::alloc
