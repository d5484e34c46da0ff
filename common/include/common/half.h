// IEEE 754 binary16 ("half") conversions, for FP16 textures and the FP16 render targets the ROP
// writes (SET_SURFACE_FORMAT F_W16Z16Y16X16, TEXTURE_FORMAT W16_Z16_Y16_X16_FLOAT).
//
// halfToFloat is exact (every half is a float). floatToHalf rounds to nearest, ties to even, as
// an IEEE conversion in the default rounding mode does: values from 65520 up become infinity,
// values below 2^-14 become denormals (or zero), and a NaN stays a NaN (its payload's top ten
// bits are kept, so a half NaN survives the round trip bit for bit).
#pragma once

#include <bit>
#include <cstdint>

namespace cf {

inline float halfToFloat(uint16_t h) {
    // FP16 texels are decoded per tap, so this is branch-free. Exponent and mantissa are moved
    // into a float's low exponent bits and rebiased by one exact multiply by 2^(127 − 15); half
    // denormals are float denormals there and come out normalised by the same multiply (this
    // relies on denormal inputs not being flushed to zero, the default floating-point mode).
    const uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
    const uint32_t magnitude = h & 0x7FFFu;
    uint32_t bits = std::bit_cast<uint32_t>(std::bit_cast<float>(magnitude << 13) * 0x1p112f);
    // Exponent 31 (infinity, NaN) must become 255; the mantissa (NaN payload) is already in place.
    bits |= magnitude >= 0x7C00u ? 0x7F800000u : 0u;
    return std::bit_cast<float>(sign | bits);
}

inline uint16_t floatToHalf(float f) {
    uint32_t x = std::bit_cast<uint32_t>(f);
    const auto sign = static_cast<uint16_t>((x >> 16) & 0x8000u);
    x &= 0x7FFFFFFFu;
    if (x >= 0x7F800000u) {  // infinity or NaN
        if (x == 0x7F800000u) return static_cast<uint16_t>(sign | 0x7C00u);
        uint32_t payload = (x >> 13) & 0x3FFu;
        if (payload == 0) payload = 0x200u;  // a NaN whose payload lives in the low bits only
        return static_cast<uint16_t>(sign | 0x7C00u | payload);
    }
    // 65520 = 65504 + half an ulp: the tie rounds to the even neighbour, which is 2^16 = inf.
    if (x >= 0x477FF000u) return static_cast<uint16_t>(sign | 0x7C00u);
    if (x < 0x38800000u) {
        // Below 2^-14 the result is a denormal m · 2^-24. Adding 0.5 puts |f| in [0.5, 1), where
        // the float ulp is exactly 2^-24, so the FPU's own round-to-nearest-even computes m
        // (m = 1024 is the smallest normal, which the same bits encode).
        const float shifted = std::bit_cast<float>(x) + 0.5f;
        return static_cast<uint16_t>(sign | (std::bit_cast<uint32_t>(shifted) - 0x3F000000u));
    }
    // Normal: rebias the exponent (127 → 15) and round 23 mantissa bits to 10, ties to even; a
    // mantissa carry correctly bumps the exponent.
    const uint32_t odd = (x >> 13) & 1u;
    x += (static_cast<uint32_t>(15 - 127) << 23) + 0xFFFu + odd;
    return static_cast<uint16_t>(sign | (x >> 13));
}

}  // namespace cf
