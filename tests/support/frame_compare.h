// Comparing two frames' resolved light accumulation (FrameImages::hdr): the tolerance rules of the
// reference proofs (lights_test.cpp, sun_test.cpp).
#pragma once

#include <cmath>
#include <cstddef>

#include "renderer/frame.h"

namespace cf::render::testing {

// RT0 holds radiance / 4 in 8 bits (renderer/src/programs.h kAccumScale; sun_test.cpp checks).
inline constexpr float kRt0Scale = 4.0f;

// Pixels whose resolved light accumulation differs by more than `steps` 8-bit steps in a channel.
inline size_t differingPixels(const FrameResult& a, const FrameResult& b, float steps) {
    size_t n = 0;
    const float tol = steps * kRt0Scale / 255.0f + 1e-6f;
    for (size_t i = 0; i < a.images.hdr.size(); i += 4)
        for (size_t c = 0; c < 3; ++c)
            if (std::abs(a.images.hdr[i + c] - b.images.hdr[i + c]) > tol) {
                ++n;
                break;
            }
    return n;
}

// The mean absolute difference per pixel (rgb summed).
inline double meanDiff(const FrameResult& a, const FrameResult& b) {
    double d = 0;
    for (size_t i = 0; i < a.images.hdr.size(); i += 4)
        for (size_t c = 0; c < 3; ++c) d += std::abs(a.images.hdr[i + c] - b.images.hdr[i + c]);
    return d / static_cast<double>(a.images.hdr.size() / 4);
}

}  // namespace cf::render::testing
