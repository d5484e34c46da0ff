// The allocator's fence labels over an emulated RSX's label area: the glue between the allocator
// (which may not know gpu_emu) and the RSX. The display-list runner owns the only instance.
#pragma once

#include <atomic>
#include <cstdint>

#include "allocator/fence.h"
#include "gpu_emu/memory.h"

namespace cf::display {

class RsxFenceLabels final : public alloc::FenceLabels {
public:
    explicit RsxFenceLabels(gpu::RsxMemory& memory) : m_mem(memory) {}
    uint32_t load(uint32_t i) const override { return m_mem.labelAt(i * alloc::kLabelStride).load(std::memory_order_acquire); }
    void store(uint32_t i, uint32_t v) override { m_mem.labelAt(i * alloc::kLabelStride).store(v, std::memory_order_release); }
    bool compareExchange(uint32_t i, uint32_t& expected, uint32_t desired) override {
        return m_mem.labelAt(i * alloc::kLabelStride).compare_exchange_strong(expected, desired, std::memory_order_acq_rel);
    }

private:
    gpu::RsxMemory& m_mem;
};

}  // namespace cf::display
