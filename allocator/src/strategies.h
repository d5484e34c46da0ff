// The three strategies' factories (allocator.cpp's CommandAllocator::create uses them).
#pragma once

#include <memory>

#include "allocator/allocator.h"

namespace cf::alloc::detail {
std::unique_ptr<CommandAllocator> makeFencedBlocks(const AllocatorConfig& config, FenceLabels& labels);
std::unique_ptr<CommandAllocator> makeRing(const AllocatorConfig& config, FenceLabels& labels);
std::unique_ptr<CommandAllocator> makeDoubleBuffer(const AllocatorConfig& config, FenceLabels& labels);

// Waiting for memory: spin briefly, then yield; the caller bounds it with its watchdog.
class WaitBackoff {
public:
    // `urgent`: the waiter is on the critical path (the head, the ring's turn holder) and polls
    // every 20 us once it sleeps; others back off to kMaxSleepUs, so five waiting SPU threads do
    // not flood two cores with wake-ups.
    void pause(bool urgent = true);
    static constexpr uint32_t kMaxSleepUs = 160;
private:
    uint32_t m_n = 0;
    uint32_t m_sleepUs = 20;
};
uint64_t nowNs();
}  // namespace cf::alloc::detail
