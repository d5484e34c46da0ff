#include "renderer/color_lut.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace cf::render {

ColorLut neutralLut(uint32_t size) {
    ColorLut lut;
    lut.title = "neutral";
    lut.size = size;
    lut.rgb.resize(size_t{size} * size * size * 3);
    const float inv = 1.0f / static_cast<float>(size - 1);
    size_t i = 0;
    for (uint32_t b = 0; b < size; ++b)
        for (uint32_t g = 0; g < size; ++g)
            for (uint32_t r = 0; r < size; ++r) {
                lut.rgb[i++] = static_cast<float>(r) * inv;
                lut.rgb[i++] = static_cast<float>(g) * inv;
                lut.rgb[i++] = static_cast<float>(b) * inv;
            }
    return lut;
}

namespace {

// Splits a line into whitespace-separated words.
std::vector<std::string_view> words(std::string_view line) {
    std::vector<std::string_view> out;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        const size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
        if (i > start) out.push_back(line.substr(start, i - start));
    }
    return out;
}

// A finite number, the whole word (strtod on a copy: the view is not terminated).
bool number(std::string_view w, float& out) {
    if (w.empty() || w.size() > 64) return false;
    const std::string s(w);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v) || std::fabs(v) > 1e6) return false;
    out = static_cast<float>(v);
    return true;
}

}  // namespace

Result<ColorLut> parseCubeLut(std::string_view text, const std::string& name) {
    ColorLut lut;
    size_t lineNo = 0;
    size_t expected = 0;
    bool sawData = false;
    auto bad = [&](const std::string& why) { return Error{"bad .cube LUT", name + ":" + std::to_string(lineNo), why}; };
    size_t pos = 0;
    while (pos < text.size()) {
        size_t eol = text.find('\n', pos);
        if (eol == std::string_view::npos) eol = text.size();
        std::string_view line = text.substr(pos, eol - pos);
        pos = eol + 1;
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        for (char c : line)
            if (static_cast<unsigned char>(c) < 0x20 && c != '\t') return bad("control character in the line");
        const std::vector<std::string_view> w = words(line);
        if (w.empty() || w[0][0] == '#') continue;
        const std::string_view key = w[0];
        const bool isNumber = (key[0] >= '0' && key[0] <= '9') || key[0] == '-' || key[0] == '+' || key[0] == '.';
        if (!isNumber) {
            if (sawData) return bad("keyword '" + std::string(key) + "' after the data lines");
            if (key == "TITLE") {
                const size_t q0 = line.find('"'), q1 = line.rfind('"');
                if (q0 == std::string_view::npos || q1 == q0) return bad("TITLE needs a quoted string");
                lut.title = std::string(line.substr(q0 + 1, q1 - q0 - 1));
            } else if (key == "LUT_3D_SIZE") {
                if (lut.size != 0) return bad("LUT_3D_SIZE given twice");
                float n = 0;
                if (w.size() != 2 || !number(w[1], n) || n != std::floor(n)) return bad("LUT_3D_SIZE needs one whole number");
                if (n < static_cast<float>(kMinLutSize) || n > static_cast<float>(kMaxLutSize))
                    return bad("LUT_3D_SIZE " + std::string(w[1]) + " is outside " + std::to_string(kMinLutSize) + " … " +
                               std::to_string(kMaxLutSize));
                lut.size = static_cast<uint32_t>(n);
                expected = size_t{lut.size} * lut.size * lut.size;
                lut.rgb.reserve(expected * 3);
            } else if (key == "LUT_1D_SIZE") {
                return bad("1D tables are not supported (the grading pass needs LUT_3D_SIZE)");
            } else if (key == "DOMAIN_MIN" || key == "DOMAIN_MAX") {
                std::array<float, 3>& d = key == "DOMAIN_MIN" ? lut.domainMin : lut.domainMax;
                if (w.size() != 4 || !number(w[1], d[0]) || !number(w[2], d[1]) || !number(w[3], d[2]))
                    return bad(std::string(key) + " needs three numbers");
            } else if (key == "LUT_3D_INPUT_RANGE") {
                float lo = 0, hi = 0;
                if (w.size() != 3 || !number(w[1], lo) || !number(w[2], hi)) return bad("LUT_3D_INPUT_RANGE needs two numbers");
                lut.domainMin = {lo, lo, lo};
                lut.domainMax = {hi, hi, hi};
            } else {
                return bad("unknown keyword '" + std::string(key) + "'");
            }
            continue;
        }
        if (lut.size == 0) return bad("data line before LUT_3D_SIZE");
        sawData = true;
        if (lut.rgb.size() / 3 >= expected)
            return bad("more than " + std::to_string(expected) + " data lines (LUT_3D_SIZE " + std::to_string(lut.size) + ")");
        float v[3];
        if (w.size() != 3) return bad("a data line needs three numbers, not " + std::to_string(w.size()));
        for (int i = 0; i < 3; ++i) {
            const std::string word(w[static_cast<size_t>(i)]);
            if (!number(word, v[i])) return bad("'" + word + "' is not a finite number");
            // The table is uploaded as FP16 (its largest finite value 65504): a larger entry would
            // become infinite and grade its pixels to NaN.
            if (std::fabs(v[i]) > 65504.0f) return bad("'" + word + "' is outside FP16's range (±65504)");
        }
        lut.rgb.insert(lut.rgb.end(), v, v + 3);
    }
    if (lut.size == 0) return Error{"bad .cube LUT", name, "no LUT_3D_SIZE line"};
    if (lut.rgb.size() / 3 != expected)
        return Error{"bad .cube LUT", name + ":" + std::to_string(lineNo),
                     std::to_string(lut.rgb.size() / 3) + " data lines where LUT_3D_SIZE " + std::to_string(lut.size) + " needs " +
                         std::to_string(expected) + " (truncated?)"};
    for (int i = 0; i < 3; ++i)
        if (!(lut.domainMin[static_cast<size_t>(i)] < lut.domainMax[static_cast<size_t>(i)]) ||
            !std::isfinite(1.0f / (lut.domainMax[static_cast<size_t>(i)] - lut.domainMin[static_cast<size_t>(i)])))
            return Error{"bad .cube LUT", name, "DOMAIN_MIN must be below DOMAIN_MAX in every channel (by more than 1e-38)"};
    return lut;
}

Result<ColorLut> loadCubeLut(const std::string& path) {
    // The type and size before a byte is read: a FIFO would block the open, a device or a
    // directory has no size to trust.
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st)) return Error{"cannot read the LUT", path, "no such file"};
    if (!std::filesystem::is_regular_file(st)) return Error{"cannot read the LUT", path, "not a regular file"};
    const uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec) return Error{"cannot read the LUT", path, "cannot determine its size"};
    if (size > kMaxLutFileBytes)
        return Error{"bad .cube LUT", path, std::to_string(size) + " bytes (at most " + std::to_string(kMaxLutFileBytes) + ")"};
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{"cannot read the LUT", path, "cannot open the file"};
    in.seekg(0, std::ios::end);
    const std::streamoff bytes = in.tellg();
    if (bytes < 0) return Error{"cannot read the LUT", path, "cannot determine its size"};
    if (static_cast<uint64_t>(bytes) > kMaxLutFileBytes)
        return Error{"bad .cube LUT", path, std::to_string(bytes) + " bytes (at most " + std::to_string(kMaxLutFileBytes) + ")"};
    in.seekg(0);
    std::string text(static_cast<size_t>(bytes), '\0');
    if (!in.read(text.data(), bytes)) return Error{"cannot read the LUT", path, "read failed"};
    return parseCubeLut(text, path);
}

}  // namespace cf::render
