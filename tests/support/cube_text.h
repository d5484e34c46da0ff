// .cube LUT texts for the tests (renderer/color_lut.h parses them).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

namespace cf::render::testing {

// A .cube text of size n whose entry (r, g, b) is f(r, g, b) (each in [0, 1]).
template <typename F>
std::string cubeText(uint32_t n, F f) {
    std::string s = "TITLE \"test\"\n# a comment\nLUT_3D_SIZE " + std::to_string(n) + "\n\n";
    char line[96];
    for (uint32_t b = 0; b < n; ++b)
        for (uint32_t g = 0; g < n; ++g)
            for (uint32_t r = 0; r < n; ++r) {
                const float x = static_cast<float>(r) / static_cast<float>(n - 1), y = static_cast<float>(g) / static_cast<float>(n - 1),
                            z = static_cast<float>(b) / static_cast<float>(n - 1);
                float o[3];
                f(x, y, z, o);
                std::snprintf(line, sizeof line, "%.6f %.6f %.6f\n", o[0], o[1], o[2]);
                s += line;
            }
    return s;
}

}  // namespace cf::render::testing
