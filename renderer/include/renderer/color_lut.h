// 3D colour look-up tables for the grading pass (docs/RENDERER.md "Post chain"): the Adobe /
// DaVinci Resolve `.cube` format, and the neutral (identity) table the frame grades with when no
// file is given.
//
// A .cube file is untrusted input: every line is checked (keywords, numbers, their count) and a
// bad file is an Error (kBadInput) naming the file, the line and the reason. Accepted: comments
// (#), blank lines, TITLE "…", LUT_3D_SIZE N (2 … kMaxLutSize), DOMAIN_MIN / DOMAIN_MAX r g b
// (min < max per channel), LUT_3D_INPUT_RANGE lo hi (Resolve's shorthand for both domains), and
// exactly N³ data lines "r g b" with red varying fastest, then green, then blue. 1D tables
// (LUT_1D_SIZE) are rejected: the pass grades through a 3D table only.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/error.h"

namespace cf::render {

inline constexpr uint32_t kMinLutSize = 2;
inline constexpr uint32_t kMaxLutSize = 64;
inline constexpr uint32_t kNeutralLutSize = 32;
inline constexpr size_t kMaxLutFileBytes = 64u << 20;

struct ColorLut {
    std::string title;
    uint32_t size = 0;  // N: N³ entries
    std::array<float, 3> domainMin{0, 0, 0}, domainMax{1, 1, 1};
    std::vector<float> rgb;  // N³ × 3, red fastest, then green, then blue

    const float* at(uint32_t r, uint32_t g, uint32_t b) const { return &rgb[(size_t{b} * size * size + size_t{g} * size + r) * 3]; }
};

// The identity table of size N: entry (r, g, b) = (r, g, b) / (N − 1).
ColorLut neutralLut(uint32_t size = kNeutralLutSize);

// Parses .cube text; `name` is the file's name in errors.
Result<ColorLut> parseCubeLut(std::string_view text, const std::string& name);
// Reads and parses a .cube file (kBadInput when unreadable, too large or invalid).
Result<ColorLut> loadCubeLut(const std::string& path);

}  // namespace cf::render
