// The RSX timing model's constants: simulated cycles at 500 MHz (PS3-FACTS.md "Hardware numbers").
//
// The command processor charges every word it consumes and every piece of back-end work; the
// sum is the GPU clock behind report timestamps and the estimated RSX time of a pass. The
// figures are first-order: they reproduce the hardware's published rates, not its micro-
// architecture.
#pragma once

#include <cstdint>

namespace cf::gpu::timing {

inline constexpr double kClockHz = 500e6;
inline constexpr uint64_t kNsPerCycle = 2;

// Front end: one register word per cycle; a flow word refetches (FIFO latency of a few cycles).
inline constexpr uint64_t kCyclesPerMethodWord = 1;
inline constexpr uint64_t kCyclesPerFlowWord = 8;

// Back end.
inline constexpr uint64_t kCyclesPerDraw = 40;          // state validation and setup per draw
inline constexpr double kCyclesPerVertex = 1.0;         // 8 vertex pipes at ~8 instructions/vertex
inline constexpr double kCyclesPerTriangle = 1.82;      // ~275 M triangles/s setup
inline constexpr double kSamplesPerCycleColor = 8.0;    // ~4 Gpixel/s colour (8 ROPs)
inline constexpr double kBytesPerCycle = 41.6;          // 20.8 GB/s local memory
inline constexpr uint64_t kCyclesPerLabelWrite = 10;
inline constexpr uint64_t kCyclesPerReportWrite = 20;
inline constexpr uint64_t kCyclesPerClear = 50;         // plus the bytes it writes
inline constexpr double kSamplesPerCycleZOnly = 16.0;   // ~8 Gsample/s depth/stencil-only
inline constexpr double kFragmentPipes = 24.0;          // pixel shader pipes
inline constexpr double kCyclesPerFragment = 8.0;       // a short G-buffer/light program, per pipe
inline constexpr double kTextureUnits = 24.0;           // one bilinear tap per unit per cycle
// ZCULL rejects a whole 8×8 block before the per-sample units: 64 samples per cycle, four times
// the z-only rate. An assumption (NVIDIA publishes no ZCULL rate for the RSX), not a measurement.
inline constexpr double kSamplesPerCycleZcull = 64.0;

// A rasterized draw: setup, then the busiest of the parallel units (ROP, depth test, shader,
// texture) — they overlap on the hardware.
template <typename Stats>
uint64_t drawCycles(const Stats& s) {
    const double setup = kCyclesPerDraw + s.vertices * kCyclesPerVertex + (s.trianglesSetUp + s.trianglesCulled) * kCyclesPerTriangle;
    const double rop = s.ropWrites / kSamplesPerCycleColor;
    const double z = s.samplesTested / kSamplesPerCycleZOnly + s.zcullRejected / kSamplesPerCycleZcull;
    const double shade = s.fragmentsShaded * kCyclesPerFragment / kFragmentPipes;
    const double tex = s.textureTaps / 4.0 / kTextureUnits;  // bilinear = 4 taps
    double busiest = rop;
    for (double v : {z, shade, tex}) busiest = v > busiest ? v : busiest;
    return static_cast<uint64_t>(setup + busiest);
}

}  // namespace cf::gpu::timing
