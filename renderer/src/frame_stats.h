// The frame's figures: per-pass counters and times from the RSX observer, and the stats JSON.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "gpu_emu/rsx.h"
#include "passes/passes.h"
#include "renderer/frame.h"

namespace cf::render {

// Host steady-clock nanoseconds.
uint64_t nowNs();

// Per-pass figures from the RSX: draws' counters and the pass-end labels, in back-end order.
class PassObserver final : public gpu::RsxObserver {
public:
    void attach(gpu::Rsx* rsx) { m_rsx = rsx; }
    // A new frame of the passes `names` (the frame graph's, in order: a pass's index is its label).
    void begin(const std::vector<std::string>& names) {
        std::lock_guard lk(m_mutex);
        m_passes.assign(names.size(), PassStats{});
        for (size_t i = 0; i < names.size(); ++i) m_passes[i].name = names[i];
        m_current = 0;
        m_lastNs = nowNs();
        m_lastGpuNs = m_rsx ? m_rsx->gpuTimeNs() : 0;
        m_ends.assign(names.size(), {0, 0});
        m_frameStartNs = m_lastNs;
    }
    void onDraw(const gpu::DrawCounters& c) override {
        std::lock_guard lk(m_mutex);
        if (m_current >= m_passes.size()) return;
        PassStats& p = m_passes[m_current];
        ++p.draws;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Observed(CF_COUNTER_IF_##Pass(p.name += c.name;))
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
    }
    void onLabelWrite(uint32_t index, uint32_t value, gpu::LabelWriter writer) override {
        if (index != kPassLabel || writer != gpu::LabelWriter::kBackEnd) return;
        const uint64_t t = nowNs();
        const uint64_t g = m_rsx ? m_rsx->gpuTimeNs() : 0;
        std::lock_guard lk(m_mutex);
        if (value >= m_passes.size()) return;
        m_passes[value].hostMs = static_cast<double>(t - m_lastNs) / 1e6;
        m_passes[value].estRsxMs = static_cast<double>(g - m_lastGpuNs) / 1e6;
        m_ends[value] = {m_lastNs, t};
        m_lastNs = t;
        m_lastGpuNs = g;
        m_current = value + 1;
    }
    std::vector<PassStats> passes() const {
        std::lock_guard lk(m_mutex);
        return m_passes;
    }
    std::vector<std::pair<uint64_t, uint64_t>> spans() const {
        std::lock_guard lk(m_mutex);
        return m_ends;
    }

private:
    mutable std::mutex m_mutex;
    gpu::Rsx* m_rsx = nullptr;
    std::vector<PassStats> m_passes;
    std::vector<std::pair<uint64_t, uint64_t>> m_ends;
    size_t m_current = 0;
    uint64_t m_lastNs = 0, m_lastGpuNs = 0, m_frameStartNs = 0;
};

}  // namespace cf::render
