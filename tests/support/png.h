// PNG files for golden-image tests (stb from Debian's libstb-dev).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cf::test {

struct Rgba8Image {
    uint32_t width = 0, height = 0;
    std::vector<uint8_t> rgba;  // row 0 at the top
};

bool writePng(const std::string& path, const Rgba8Image& image);
bool readPng(const std::string& path, Rgba8Image& image);

// Compares per channel; returns the number of pixels with any channel off by more than
// `tolerance`, and the largest difference seen.
struct ImageDiff {
    uint32_t pixelsOver = 0;
    int maxDifference = 0;
};
ImageDiff compare(const Rgba8Image& a, const Rgba8Image& b, int tolerance);

// Golden-image check: compares `image` with tests/golden/NAME.png (within `tolerance`), writing
// the result beside the test binary as NAME.actual.png. With CELLFRAME_UPDATE_GOLDEN=1 the golden
// file is rewritten instead (see tools/promote-golden). Returns "" on success, else why not.
std::string checkGolden(const std::string& name, const Rgba8Image& image, int tolerance);

}  // namespace cf::test
