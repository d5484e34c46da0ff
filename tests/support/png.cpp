#include "png.h"

#include <cstdlib>
#include <filesystem>

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

namespace cf::test {

bool writePng(const std::string& path, const Rgba8Image& image) {
    return stbi_write_png(path.c_str(), static_cast<int>(image.width), static_cast<int>(image.height), 4, image.rgba.data(),
                          static_cast<int>(image.width * 4)) != 0;
}

bool readPng(const std::string& path, Rgba8Image& image) {
    int w = 0, h = 0, n = 0;
    unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 4);
    if (!data) return false;
    image.width = static_cast<uint32_t>(w);
    image.height = static_cast<uint32_t>(h);
    image.rgba.assign(data, data + size_t{image.width} * image.height * 4);
    stbi_image_free(data);
    return true;
}

ImageDiff compare(const Rgba8Image& a, const Rgba8Image& b, int tolerance) {
    ImageDiff d;
    if (a.width != b.width || a.height != b.height) {
        d.pixelsOver = UINT32_MAX;
        return d;
    }
    for (size_t p = 0; p < size_t{a.width} * a.height; ++p) {
        bool over = false;
        for (int c = 0; c < 4; ++c) {
            const int diff = std::abs(int{a.rgba[p * 4 + c]} - int{b.rgba[p * 4 + c]});
            d.maxDifference = std::max(d.maxDifference, diff);
            over |= diff > tolerance;
        }
        d.pixelsOver += over;
    }
    return d;
}

std::string checkGolden(const std::string& name, const Rgba8Image& image, int tolerance) {
    const std::string golden = std::string(CELLFRAME_SOURCE_DIR) + "/tests/golden/" + name + ".png";
    writePng(name + ".actual.png", image);
    if (std::getenv("CELLFRAME_UPDATE_GOLDEN")) {
        if (!writePng(golden, image)) return "cannot write " + golden;
        return "";
    }
    Rgba8Image expected;
    if (!readPng(golden, expected)) return "cannot read " + golden + " (promote one with tools/promote-golden)";
    const ImageDiff d = compare(image, expected, tolerance);
    if (d.pixelsOver == 0) return "";
    if (d.pixelsOver == UINT32_MAX) return "size differs from " + golden;
    return std::to_string(d.pixelsOver) + " pixels differ from " + golden + " by more than " + std::to_string(tolerance) +
           " (max " + std::to_string(d.maxDifference) + "); the result is " +
           (std::filesystem::current_path() / (name + ".actual.png")).string();
}

}  // namespace cf::test
