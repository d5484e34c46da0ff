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
    void pause();
private:
    uint32_t m_n = 0;
};
uint64_t nowNs();
}  // namespace cf::alloc::detail
