// Film grain: the maths both implementations run, the RSX's fragment program (kFpGrain) and the
// SPU tile jobs (passes/grain.cpp), so the two give the same bits (docs/RENDERER.md "Post chain:
// film grain on the SPUs"). Integer only: no float rounding can differ between the two sides.
//
// Per pixel (x, y) of frame `frame`: a noise value n from a hash of (seed, frame, x, y) — the sum
// of two uniform bytes minus 255, a triangular distribution in [−255, 255] as the sum of many
// silver grains tends to a bell —, scaled by the pixel's luminance response w = Y·(255 − Y) / 64
// (0 in pure black and white, 254 at mid-grey: film grain shows most in the mid-tones, the toe and
// the shoulder of the curve hide it) and by the strength s (0 … 256 = strength · 256). The offset
// d = round(n · w · s / 2^16) is added to R, G and B alike (monochrome grain, as the developed
// silver is) and clamped to 0 … 255; alpha is kept.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace cf::render::grain {

// RenderOptions::grainStrength (0 … 1) as the integer the maths uses.
inline uint32_t strengthSteps(float strength) {
    return static_cast<uint32_t>(std::lround(std::clamp(strength, 0.0f, 1.0f) * 256.0f));
}

// A 32-bit integer hash with full avalanche (Chris Wellons' "lowbias32").
constexpr uint32_t lowbias32(uint32_t x) {
    x ^= x >> 16;
    x *= 0x7FEB352Du;
    x ^= x >> 15;
    x *= 0x846CA68Bu;
    x ^= x >> 16;
    return x;
}

// The frame's key: seed and frame mixed once per frame, then per pixel one more round.
constexpr uint32_t frameKey(uint32_t seed, uint64_t frame) {
    return lowbias32(lowbias32(seed ^ 0x6A09E667u) + static_cast<uint32_t>(frame) + lowbias32(static_cast<uint32_t>(frame >> 32)));
}

// The noise of pixel (x, y) (x, y < 2^16): −255 … 255, triangular.
constexpr int32_t noise(uint32_t key, uint32_t x, uint32_t y) {
    const uint32_t h = lowbias32(key ^ (x | y << 16));
    return static_cast<int32_t>(h & 0xFFu) + static_cast<int32_t>((h >> 8) & 0xFFu) - 255;
}

// One A8R8G8B8 texel (0xAARRGGBB) with its grain.
constexpr uint32_t apply(uint32_t argb, uint32_t key, uint32_t strength, uint32_t x, uint32_t y) {
    const int32_t r = static_cast<int32_t>((argb >> 16) & 0xFFu), g = static_cast<int32_t>((argb >> 8) & 0xFFu),
                  b = static_cast<int32_t>(argb & 0xFFu);
    const int32_t luma = (54 * r + 183 * g + 19 * b + 128) >> 8;  // Rec. 709 weights in 1/256 (sum 256)
    const int32_t response = (luma * (255 - luma)) >> 6;           // 0 … 254
    const int32_t d = (noise(key, x, y) * response * static_cast<int32_t>(strength) + 32768) >> 16;  // |d| ≤ 253
    auto add = [d](int32_t c) { return static_cast<uint32_t>(std::clamp(c + d, 0, 255)); };
    return (argb & 0xFF000000u) | add(r) << 16 | add(g) << 8 | add(b);
}

}  // namespace cf::render::grain
