// Texture units: register decoding, filters, wrap modes, mip selection, formats, depth compare
// (PCF) and bind()'s validation; the half-float conversions the FP16 formats rely on.
#include "texture.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "cmdbuf/args.h"
#include "cmdbuf/method.h"
#include "half.h"

using namespace cf::gpu;
namespace gcm = cmdbuf::gcm;
namespace args = cmdbuf::args;
using cmdbuf::Method;

namespace {

constexpr float kTol = 1e-5f;          // float filtering of exact inputs
constexpr float kUnorm8 = 0.5f / 255;  // half an 8-bit step

class TextureTest : public ::testing::Test {
protected:
    RsxMemory mem{1 << 20};

    uint8_t* at(uint32_t offset, size_t bytes) {
        uint8_t* p = mem.translate(Location::kLocal, offset, bytes);
        EXPECT_NE(p, nullptr);
        return p;
    }
    void put32(uint32_t offset, uint32_t v) { std::memcpy(at(offset, 4), &v, 4); }
    void put16(uint32_t offset, uint16_t v) { std::memcpy(at(offset, 2), &v, 2); }
    void putF(uint32_t offset, float v) { std::memcpy(at(offset, 4), &v, 4); }

    static TextureDesc makeDesc(uint32_t format, uint32_t w, uint32_t h, uint32_t pitch, uint32_t levels = 1) {
        TextureDesc d;
        d.enabled = true;
        d.format = format;
        d.linear = true;
        d.width = w;
        d.height = h;
        d.pitch = pitch;
        d.levels = levels;
        d.wrapS = d.wrapT = gcm::TextureWrap::CLAMP_TO_EDGE;
        d.minFilter = gcm::TextureMinFilter::LINEAR;
        d.magFilter = gcm::TextureMagFilter::LINEAR;
        return d;
    }

    TextureSampler bindOk(const TextureDesc& d) {
        TextureSampler s;
        std::string error;
        EXPECT_TRUE(s.bind(d, mem, &error)) << error;
        return s;
    }

    // A row of X32_FLOAT texels 10, 20, 30, 40 (along s, or along t when `vertical`), with a
    // border colour whose red is 1.0: every wrap outcome gives a distinct value.
    TextureDesc wrapTexture(bool vertical, uint32_t wrap, bool linear) {
        for (uint32_t i = 0; i < 4; ++i) putF(vertical ? i * 16 : i * 4, 10.0f * static_cast<float>(i + 1));
        TextureDesc d = vertical ? makeDesc(gcm::TextureFormat::X32_FLOAT, 1, 4, 16)
                                 : makeDesc(gcm::TextureFormat::X32_FLOAT, 4, 1, 16);
        (vertical ? d.wrapT : d.wrapS) = wrap;
        d.borderColor = 0x00FF0000u;
        d.minFilter = linear ? gcm::TextureMinFilter::LINEAR : gcm::TextureMinFilter::NEAREST;
        d.magFilter = linear ? gcm::TextureMagFilter::LINEAR : gcm::TextureMagFilter::NEAREST;
        return d;
    }
    float sampleWrap(bool vertical, uint32_t wrap, bool linear, float coord) {
        TextureSampler s = bindOk(wrapTexture(vertical, wrap, linear));
        float out[4];
        if (vertical) s.sample(0.5f, coord, 0.0f, out);
        else s.sample(coord, 0.5f, 0.0f, out);
        return out[0];
    }

    // A 16×16 A8R8G8B8 chain of 5 levels; level i is filled with red = 50·i (so the level a
    // sample came from reads back as red · 255 / 50).
    TextureDesc mipTexture(uint32_t minFilter) {
        uint32_t offset = 0;
        for (uint32_t i = 0; i < 5; ++i) {
            const uint32_t h = 16 >> i;
            for (uint32_t y = 0; y < h; ++y)
                for (uint32_t x = 0; x < (16u >> i); ++x) put32(offset + y * 64 + x * 4, 0xFF000000u | ((50u * i) << 16));
            offset += 64 * h;
        }
        TextureDesc d = makeDesc(gcm::TextureFormat::A8R8G8B8, 16, 16, 64, 5);
        d.minFilter = minFilter;
        d.maxLod = 12;
        return d;
    }
};

// A quad at (0.5, 0.5) whose coordinates step `texels` base-level texels per pixel (16×16).
void stepQuad(float texels, float u[4], float v[4]) {
    const float d = texels / 16.0f;
    const float us[4] = {0.5f, 0.5f + d, 0.5f, 0.5f + d}, vs[4] = {0.5f, 0.5f, 0.5f + d, 0.5f + d};
    for (int i = 0; i < 4; ++i) u[i] = us[i], v[i] = vs[i];
}

float levelOf(const float rgba[4]) { return rgba[0] * 255.0f / 50.0f; }

void setReg(std::vector<uint32_t>& regs, Method m, uint32_t index, uint32_t value) {
    regs[cmdbuf::methodInfo(m).address(index) / 4] = value;
}

}  // namespace

// ---- half floats ------------------------------------------------------------------------------

TEST(Half, KnownValues) {
    EXPECT_EQ(halfToFloat(0x3C00), 1.0f);
    EXPECT_EQ(halfToFloat(0xC000), -2.0f);
    EXPECT_EQ(halfToFloat(0x7BFF), 65504.0f);
    EXPECT_EQ(halfToFloat(0x0400), 0x1p-14f);          // smallest normal
    EXPECT_EQ(halfToFloat(0x0001), 0x1p-24f);          // smallest denormal
    EXPECT_EQ(halfToFloat(0x03FF), 1023 * 0x1p-24f);   // largest denormal
    EXPECT_TRUE(std::signbit(halfToFloat(0x8000)) && halfToFloat(0x8000) == 0.0f);
    EXPECT_EQ(halfToFloat(0x7C00), INFINITY);
    EXPECT_EQ(halfToFloat(0xFC00), -INFINITY);
    EXPECT_TRUE(std::isnan(halfToFloat(0x7E00)));

    EXPECT_EQ(floatToHalf(1.0f), 0x3C00);
    EXPECT_EQ(floatToHalf(-0.0f), 0x8000);
    EXPECT_EQ(floatToHalf(1.0f + 0x1p-11f), 0x3C00);         // tie → even (mantissa 0)
    EXPECT_EQ(floatToHalf(1.0f + 3 * 0x1p-11f), 0x3C02);     // tie → even (mantissa 2)
    EXPECT_EQ(floatToHalf(1.0f + 0x1p-11f + 0x1p-20f), 0x3C01);  // just above the tie
    EXPECT_EQ(floatToHalf(65519.0f), 0x7BFF);
    EXPECT_EQ(floatToHalf(65520.0f), 0x7C00);                // tie at the top rounds to inf
    EXPECT_EQ(floatToHalf(1e30f), 0x7C00);
    EXPECT_EQ(floatToHalf(-INFINITY), 0xFC00);
    EXPECT_EQ(floatToHalf(0x1p-25f), 0x0000);                // half the smallest denormal: tie → 0
    EXPECT_EQ(floatToHalf(3 * 0x1p-25f), 0x0002);            // 1.5 denormal steps: tie → 2
    EXPECT_EQ(floatToHalf(0x1p-25f + 0x1p-40f), 0x0001);
    EXPECT_EQ(floatToHalf(0x1p-14f - 0x1p-30f), 0x0400);     // rounds up into the normals
    EXPECT_EQ(floatToHalf(1e-10f), 0x0000);
    const uint16_t nan = floatToHalf(std::bit_cast<float>(0x7F800001u));  // payload in low bits only
    EXPECT_EQ(nan & 0x7C00, 0x7C00);
    EXPECT_NE(nan & 0x03FF, 0);
}

TEST(Half, RoundTripsAllValues) {
    int nans = 0;
    for (uint32_t h = 0; h < 65536; ++h) {
        const float f = halfToFloat(static_cast<uint16_t>(h));
        const uint16_t back = floatToHalf(f);
        if ((h & 0x7C00) == 0x7C00 && (h & 0x3FF) != 0) {
            ++nans;
            ASSERT_TRUE(std::isnan(f)) << h;
            ASSERT_EQ(back & 0x7C00, 0x7C00) << h;
            ASSERT_NE(back & 0x3FF, 0) << h;  // still a NaN, not an infinity
        } else {
            ASSERT_EQ(back, h) << "half " << h << " -> " << f;
        }
    }
    EXPECT_EQ(nans, 2 * 1023);
}

// Property: for any float in the half range, the result is a nearest half, and on a tie the even one.
TEST(Half, RoundsToNearestEven) {
    std::mt19937 rng(1234);
    std::uniform_int_distribution<uint32_t> bits(0, 0x477FEFFFu);  // |f| below 65520
    for (int i = 0; i < 200000; ++i) {
        const uint32_t b = bits(rng) | (i & 1 ? 0x80000000u : 0u);
        const float f = std::bit_cast<float>(b);
        const uint16_t h = floatToHalf(f);
        const double x = std::fabs(static_cast<double>(f));
        const uint16_t mag = h & 0x7FFF;
        ASSERT_LT(mag, 0x7C00) << f;
        const double here = std::fabs(static_cast<double>(halfToFloat(mag)));
        const double below = mag > 0 ? static_cast<double>(halfToFloat(static_cast<uint16_t>(mag - 1))) : -1.0;
        const double above = static_cast<double>(halfToFloat(static_cast<uint16_t>(mag + 1)));
        const double err = std::fabs(here - x);
        ASSERT_LE(err, std::fabs(above - x)) << f;
        if (mag > 0) {
            ASSERT_LE(err, std::fabs(below - x)) << f;
        }
        if (err == std::fabs(above - x) || (mag > 0 && err == std::fabs(below - x))) {
            ASSERT_EQ(mag & 1, 0) << f;  // a tie went to the even neighbour
        }
        if (x != 0) {
            ASSERT_EQ(h >> 15, b >> 31) << f;
        }
    }
}

// ---- register decoding -------------------------------------------------------------------------

TEST(TextureDesc, DecodesUnitRegisters) {
    std::vector<uint32_t> regs(cmdbuf::kRegisterSlots, 0);
    const uint32_t unit = 5;
    setReg(regs, Method::NV4097_SET_TEXTURE_OFFSET, unit, 0x123400);
    setReg(regs, Method::NV4097_SET_TEXTURE_FORMAT, unit,
           args::NV4097_SET_TEXTURE_FORMAT{.location = 2, .cubemap = false, .border = true, .dimension = 2,
                                           .format = gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT, .linear = true,
                                           .unnormalized = true, .format_bit7 = true, .mipmap = 3}
               .pack());
    setReg(regs, Method::NV4097_SET_TEXTURE_ADDRESS, unit,
           args::NV4097_SET_TEXTURE_ADDRESS{.wrap_s = gcm::TextureWrap::MIRROR, .wrap_t = gcm::TextureWrap::BORDER,
                                            .zfunc = gcm::TextureZfunc::LEQUAL}
               .pack());
    setReg(regs, Method::NV4097_SET_TEXTURE_CONTROL0, unit,
           args::NV4097_SET_TEXTURE_CONTROL0{.max_lod = 0x280, .min_lod = 0x180, .enable = true}.pack());
    setReg(regs, Method::NV4097_SET_TEXTURE_FILTER, unit,
           args::NV4097_SET_TEXTURE_FILTER{.bias = 0x1F80, .min = gcm::TextureMinFilter::LINEAR_LINEAR,
                                           .mag = gcm::TextureMagFilter::NEAREST}
               .pack());
    setReg(regs, Method::NV4097_SET_TEXTURE_IMAGE_RECT, unit,
           args::NV4097_SET_TEXTURE_IMAGE_RECT{.height = 48, .width = 64}.pack());
    setReg(regs, Method::NV4097_SET_TEXTURE_BORDER_COLOR, unit, 0x80FF4020u);
    setReg(regs, Method::NV4097_SET_TEXTURE_CONTROL3, unit, args::NV4097_SET_TEXTURE_CONTROL3{.pitch = 512}.pack());

    const TextureDesc d = TextureDesc::fromRegisters(regs.data(), unit);
    EXPECT_EQ(d.unit, unit);
    EXPECT_TRUE(d.enabled);
    EXPECT_EQ(d.location, Location::kMain);
    EXPECT_EQ(d.offset, 0x123400u);
    EXPECT_EQ(d.format, gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT);
    EXPECT_TRUE(d.linear);
    EXPECT_TRUE(d.unnormalized);
    EXPECT_FALSE(d.cubemap);
    EXPECT_EQ(d.dimension, 2u);
    EXPECT_EQ(d.levels, 3u);
    EXPECT_EQ(d.width, 64u);
    EXPECT_EQ(d.height, 48u);
    EXPECT_EQ(d.pitch, 512u);
    EXPECT_EQ(d.wrapS, gcm::TextureWrap::MIRROR);
    EXPECT_EQ(d.wrapT, gcm::TextureWrap::BORDER);
    EXPECT_EQ(d.zfunc, gcm::TextureZfunc::LEQUAL);
    EXPECT_EQ(d.minFilter, gcm::TextureMinFilter::LINEAR_LINEAR);
    EXPECT_EQ(d.magFilter, gcm::TextureMagFilter::NEAREST);
    EXPECT_FLOAT_EQ(d.minLod, 1.5f);   // 0x180 / 256
    EXPECT_FLOAT_EQ(d.maxLod, 2.5f);   // 0x280 / 256
    EXPECT_FLOAT_EQ(d.lodBias, -0.5f); // 13-bit two's complement 0x1F80 = −128
    EXPECT_EQ(d.borderColor, 0x80FF4020u);
    EXPECT_FALSE(d.isShadowCompare());  // not a depth format

    // Other units are untouched; a positive bias; location LOCAL.
    setReg(regs, Method::NV4097_SET_TEXTURE_FILTER, 0, args::NV4097_SET_TEXTURE_FILTER{.bias = 0x0FFF}.pack());
    setReg(regs, Method::NV4097_SET_TEXTURE_FORMAT, 0, args::NV4097_SET_TEXTURE_FORMAT{.location = 1}.pack());
    const TextureDesc d0 = TextureDesc::fromRegisters(regs.data(), 0);
    EXPECT_FLOAT_EQ(d0.lodBias, 4095.0f / 256.0f);
    EXPECT_EQ(d0.location, Location::kLocal);
    EXPECT_FALSE(d0.enabled);
}

TEST(TextureDesc, ShadowCompareNeedsDepthFormatAndARealZfunc) {
    TextureDesc d;
    d.format = gcm::TextureFormat::DEPTH24_D8;
    for (uint32_t z = 0; z < 8; ++z) {
        d.zfunc = z;
        EXPECT_EQ(d.isShadowCompare(), z != gcm::TextureZfunc::NEVER && z != gcm::TextureZfunc::ALWAYS) << z;
    }
    d.format = gcm::TextureFormat::DEPTH16;
    d.zfunc = gcm::TextureZfunc::GREATER;
    EXPECT_TRUE(d.isShadowCompare());
    d.format = gcm::TextureFormat::X32_FLOAT;
    EXPECT_FALSE(d.isShadowCompare());
}

// ---- filters -----------------------------------------------------------------------------------

TEST_F(TextureTest, NearestAndBilinearAtKnownCoordinates) {
    // 2×2: red green / blue white.
    put32(0, 0xFFFF0000u);
    put32(4, 0xFF00FF00u);
    put32(16, 0xFF0000FFu);
    put32(20, 0x80FFFFFFu);
    TextureDesc d = makeDesc(gcm::TextureFormat::A8R8G8B8, 2, 2, 16);

    d.magFilter = gcm::TextureMagFilter::NEAREST;
    TextureSampler n = bindOk(d);
    float c[4];
    n.sample(0.25f, 0.25f, 0.0f, c);
    EXPECT_NEAR(c[0], 1.0f, kTol); EXPECT_NEAR(c[1], 0.0f, kTol); EXPECT_NEAR(c[3], 1.0f, kTol);
    n.sample(0.99f, 0.01f, 0.0f, c);
    EXPECT_NEAR(c[1], 1.0f, kTol); EXPECT_NEAR(c[0], 0.0f, kTol);
    n.sample(0.49f, 0.51f, 0.0f, c);  // just inside texel (0, 1)
    EXPECT_NEAR(c[2], 1.0f, kTol); EXPECT_NEAR(c[0], 0.0f, kTol);
    n.sample(0.51f, 0.51f, 0.0f, c);
    EXPECT_NEAR(c[0], 1.0f, kTol); EXPECT_NEAR(c[3], 128.0f / 255.0f, kTol);
    EXPECT_EQ(n.taps(), 4u);

    d.magFilter = gcm::TextureMagFilter::LINEAR;
    TextureSampler b = bindOk(d);
    b.sample(0.25f, 0.25f, 0.0f, c);  // a texel centre: that texel alone
    EXPECT_NEAR(c[0], 1.0f, kTol); EXPECT_NEAR(c[1], 0.0f, kTol); EXPECT_NEAR(c[2], 0.0f, kTol);
    b.sample(0.5f, 0.5f, 0.0f, c);    // the middle: the four-texel average
    EXPECT_NEAR(c[0], 0.5f, kTol); EXPECT_NEAR(c[1], 0.5f, kTol); EXPECT_NEAR(c[2], 0.5f, kTol);
    EXPECT_NEAR(c[3], (3.0f + 128.0f / 255.0f) / 4.0f, kTol);
    b.sample(0.375f, 0.25f, 0.0f, c); // a quarter of the way from red to green
    EXPECT_NEAR(c[0], 0.75f, kTol); EXPECT_NEAR(c[1], 0.25f, kTol); EXPECT_NEAR(c[2], 0.0f, kTol);
    b.sample(0.375f, 0.625f, 0.0f, c);  // weights ¼ right, ¾ down: rows (.75, .25, 0), (.25, .25, 1)
    EXPECT_NEAR(c[0], 0.375f, kTol); EXPECT_NEAR(c[1], 0.25f, kTol); EXPECT_NEAR(c[2], 0.75f, kTol);
    EXPECT_EQ(b.taps(), 4u * 4u);
}

// Texels 10 20 30 40 along one axis (centres at 1/8, 3/8, 5/8, 7/8), border red = 1. Each mode
// is checked on s and on t, so both registers' fields are exercised.
TEST_F(TextureTest, WrapModesNearest) {
    struct Case { uint32_t wrap; float coord; float expected; };
    const Case cases[] = {
        {gcm::TextureWrap::WRAP, 1.125f, 10},   {gcm::TextureWrap::WRAP, -0.125f, 40},
        {gcm::TextureWrap::WRAP, -3.375f, 30},  {gcm::TextureWrap::WRAP, 7.875f, 40},
        {gcm::TextureWrap::MIRROR, 1.125f, 40}, {gcm::TextureWrap::MIRROR, 1.625f, 20},
        {gcm::TextureWrap::MIRROR, -0.125f, 10}, {gcm::TextureWrap::MIRROR, 2.125f, 10},
        {gcm::TextureWrap::MIRROR, -1.125f, 40},
        {gcm::TextureWrap::CLAMP_TO_EDGE, 1.5f, 40}, {gcm::TextureWrap::CLAMP_TO_EDGE, -0.5f, 10},
        {gcm::TextureWrap::CLAMP_TO_EDGE, 100.0f, 40},
        {gcm::TextureWrap::BORDER, 1.5f, 1}, {gcm::TextureWrap::BORDER, -0.01f, 1},
        {gcm::TextureWrap::BORDER, 0.99f, 40},
        {gcm::TextureWrap::CLAMP, 1.5f, 40}, {gcm::TextureWrap::CLAMP, -0.5f, 10},  // nearest: as clamp to edge
        {gcm::TextureWrap::MIRROR_ONCE_CLAMP_TO_EDGE, -0.125f, 10},
        {gcm::TextureWrap::MIRROR_ONCE_CLAMP_TO_EDGE, -0.875f, 40},
        {gcm::TextureWrap::MIRROR_ONCE_CLAMP_TO_EDGE, -1.5f, 40},
        {gcm::TextureWrap::MIRROR_ONCE_CLAMP_TO_EDGE, 1.5f, 40},
        {gcm::TextureWrap::MIRROR_ONCE_BORDER, -0.375f, 20}, {gcm::TextureWrap::MIRROR_ONCE_BORDER, -1.5f, 1},
        {gcm::TextureWrap::MIRROR_ONCE_CLAMP, -1.5f, 40},
    };
    for (const bool vertical : {false, true})
        for (const Case& c : cases)
            EXPECT_NEAR(sampleWrap(vertical, c.wrap, false, c.coord), c.expected, kTol)
                << "wrap " << c.wrap << " at " << c.coord << (vertical ? " on t" : " on s");
}

TEST_F(TextureTest, WrapModesBilinear) {
    struct Case { uint32_t wrap; float coord; float expected; };
    const Case cases[] = {
        {gcm::TextureWrap::WRAP, 1.0f, 25},    // texel 3 and texel 0, half each
        {gcm::TextureWrap::WRAP, -0.0625f, 32.5f},  // x = −0.75: ¾ of texel 3, ¼ of texel 0
        {gcm::TextureWrap::WRAP, 1.25f, 15},   // between texels 0 and 1
        {gcm::TextureWrap::MIRROR, 1.0f, 40},  // the mirrored edge repeats texel 3
        {gcm::TextureWrap::MIRROR, 1.25f, 35}, // mirrored 0.75: texels 2 and 3
        {gcm::TextureWrap::MIRROR, -0.25f, 15},
        {gcm::TextureWrap::CLAMP_TO_EDGE, 1.0f, 40}, {gcm::TextureWrap::CLAMP_TO_EDGE, -2.0f, 10},
        {gcm::TextureWrap::BORDER, 1.0f, 20.5f},   // half texel 3, half border
        {gcm::TextureWrap::BORDER, 0.0f, 5.5f},
        {gcm::TextureWrap::BORDER, 1.5f, 1},
        {gcm::TextureWrap::CLAMP, 1.5f, 20.5f},    // GL_CLAMP: clamped to 1, half in the border
        {gcm::TextureWrap::CLAMP, -3.0f, 5.5f},
        {gcm::TextureWrap::CLAMP, 0.5f, 25},
        {gcm::TextureWrap::MIRROR_ONCE_CLAMP_TO_EDGE, -0.25f, 15},
        {gcm::TextureWrap::MIRROR_ONCE_CLAMP_TO_EDGE, -0.0625f, 10},  // mirrored 0.0625: x = −0.25 → edge
        {gcm::TextureWrap::MIRROR_ONCE_BORDER, -1.0f, 20.5f},
        {gcm::TextureWrap::MIRROR_ONCE_CLAMP, -2.0f, 20.5f},
    };
    for (const bool vertical : {false, true})
        for (const Case& c : cases)
            EXPECT_NEAR(sampleWrap(vertical, c.wrap, true, c.coord), c.expected, 1e-4f)
                << "wrap " << c.wrap << " at " << c.coord << (vertical ? " on t" : " on s");
}

TEST_F(TextureTest, UnnormalizedCoordinatesAreTexels) {
    TextureDesc d = wrapTexture(false, gcm::TextureWrap::CLAMP_TO_EDGE, true);
    d.unnormalized = true;
    TextureSampler s = bindOk(d);
    float c[4];
    s.sample(2.0f, 0.5f, 0.0f, c);  // between texels 1 and 2
    EXPECT_NEAR(c[0], 25.0f, 1e-4f);
    s.sample(3.5f, 0.5f, 0.0f, c);
    EXPECT_NEAR(c[0], 40.0f, 1e-4f);
}

TEST_F(TextureTest, NonFiniteCoordinatesStayInsideTheTexture) {
    for (const uint32_t wrap : {gcm::TextureWrap::WRAP, gcm::TextureWrap::MIRROR, gcm::TextureWrap::CLAMP_TO_EDGE,
                                gcm::TextureWrap::BORDER, gcm::TextureWrap::CLAMP, gcm::TextureWrap::MIRROR_ONCE_BORDER})
        for (const float coord : {NAN, INFINITY, -INFINITY, 3e38f, -3e38f})
            for (const bool linear : {false, true}) {
                const float r = sampleWrap(false, wrap, linear, coord);
                EXPECT_TRUE(r >= 1.0f && r <= 40.0f) << "wrap " << wrap << " at " << coord << " gave " << r;
            }
}

// ---- mip selection -----------------------------------------------------------------------------

TEST_F(TextureTest, LodFromQuadDerivativesSelectsTheLevel) {
    TextureSampler s = bindOk(mipTexture(gcm::TextureMinFilter::NEAREST_NEAREST));
    float u[4], v[4], out[4][4];
    const struct { float step; float level; } cases[] = {
        {1.0f, 0}, {0.5f, 0}, {2.0f, 1}, {4.0f, 2}, {8.0f, 3}, {16.0f, 4}, {64.0f, 4},  // clamped to the chain
        {2.0f * 1.41f, 1},  // λ = 1.496: rounds to level 1
        {2.0f * 1.42f, 2},  // λ = 1.506
    };
    for (const auto& c : cases) {
        stepQuad(c.step, u, v);
        s.sampleQuad(u, v, out);
        for (int i = 0; i < 4; ++i) EXPECT_NEAR(levelOf(out[i]), c.level, 0.01f) << "step " << c.step << " pixel " << i;
    }
    // NEAREST mip selection rounds ties down (GL: level 0 up to λ = ½, then ⌈λ + ½⌉ − 1).
    float c[4];
    for (const auto& [lambda, level] : {std::pair{0.5f, 0.0f}, {0.51f, 1.0f}, {1.5f, 1.0f}, {1.51f, 2.0f}, {2.5f, 2.0f}}) {
        s.sample(0.5f, 0.5f, lambda, c);
        EXPECT_NEAR(levelOf(c), level, 0.01f) << "lambda " << lambda;
    }
    // The longer of the two footprint sides decides: 4 texels across x, 1 down y.
    const float ua[4] = {0.5f, 0.75f, 0.5f, 0.75f}, va[4] = {0.5f, 0.5f, 0.5625f, 0.5625f};
    s.sampleQuad(ua, va, out);
    EXPECT_NEAR(levelOf(out[0]), 2.0f, 0.01f);
    // Diagonal steps: |(3, 4)| = 5 texels → λ = log2 5 = 2.32 → level 2.
    const float ud[4] = {0.5f, 0.5f + 3 / 16.0f, 0.5f, 0.5f - 4 / 16.0f};
    const float vd[4] = {0.5f, 0.5f + 4 / 16.0f, 0.5f, 0.5f + 3 / 16.0f};
    s.sampleQuad(ud, vd, out);
    EXPECT_NEAR(levelOf(out[0]), 2.0f, 0.01f);
}

TEST_F(TextureTest, TrilinearBlendsAdjacentLevels) {
    TextureSampler s = bindOk(mipTexture(gcm::TextureMinFilter::LINEAR_LINEAR));
    float u[4], v[4], out[4][4];
    for (const float lambda : {0.25f, 1.0f, 1.5f, 2.25f, 3.75f}) {
        stepQuad(std::exp2(lambda), u, v);
        s.resetTaps();
        s.sampleQuad(u, v, out);
        for (int i = 0; i < 4; ++i) EXPECT_NEAR(levelOf(out[i]), lambda, 1e-3f) << "lambda " << lambda;
        const bool onLevel = lambda == std::floor(lambda);
        EXPECT_EQ(s.taps(), onLevel ? 16u : 32u) << lambda;  // trilinear = 8 per pixel, 4 when exactly on a level
    }
    // Above the last level the LOD saturates there.
    stepQuad(64.0f, u, v);
    s.sampleQuad(u, v, out);
    EXPECT_NEAR(levelOf(out[0]), 4.0f, 1e-3f);

    // NEAREST_LINEAR: nearest texels, still blended between levels (2 taps a pixel).
    TextureSampler nl = bindOk(mipTexture(gcm::TextureMinFilter::NEAREST_LINEAR));
    stepQuad(std::exp2(2.5f), u, v);
    nl.sampleQuad(u, v, out);
    EXPECT_NEAR(levelOf(out[3]), 2.5f, 1e-3f);
    EXPECT_EQ(nl.taps(), 8u);
}

TEST_F(TextureTest, LodBiasAndClamps) {
    float u[4], v[4], out[4][4];
    stepQuad(1.0f, u, v);  // λ = 0
    TextureDesc d = mipTexture(gcm::TextureMinFilter::NEAREST_NEAREST);
    d.lodBias = 1.0f;
    TextureSampler biased = bindOk(d);
    biased.sampleQuad(u, v, out);
    EXPECT_NEAR(levelOf(out[0]), 1.0f, 0.01f);

    stepQuad(16.0f, u, v);  // λ = 4
    d = mipTexture(gcm::TextureMinFilter::NEAREST_NEAREST);
    d.maxLod = 1.0f;
    TextureSampler capped = bindOk(d);
    capped.sampleQuad(u, v, out);
    EXPECT_NEAR(levelOf(out[0]), 1.0f, 0.01f);

    stepQuad(1.0f, u, v);
    d = mipTexture(gcm::TextureMinFilter::NEAREST_NEAREST);
    d.minLod = 3.0f;
    TextureSampler floored = bindOk(d);
    floored.sampleQuad(u, v, out);
    EXPECT_NEAR(levelOf(out[0]), 3.0f, 0.01f);

    stepQuad(16.0f, u, v);  // λ = 4, but only 2 levels declared
    d = mipTexture(gcm::TextureMinFilter::NEAREST_NEAREST);
    d.levels = 2;
    TextureSampler shortChain = bindOk(d);
    shortChain.sampleQuad(u, v, out);
    EXPECT_NEAR(levelOf(out[0]), 1.0f, 0.01f);

    // A min filter without mips reads the base level whatever the LOD.
    d = mipTexture(gcm::TextureMinFilter::LINEAR);
    TextureSampler noMips = bindOk(d);
    noMips.sampleQuad(u, v, out);
    EXPECT_NEAR(levelOf(out[0]), 0.0f, 0.01f);
}

TEST_F(TextureTest, QuadEqualsPerPixelSamplesAtTheQuadLod) {
    TextureSampler s = bindOk(mipTexture(gcm::TextureMinFilter::LINEAR_LINEAR));
    float u[4], v[4], quad[4][4];
    stepQuad(std::exp2(1.3f), u, v);
    s.sampleQuad(u, v, quad);
    for (int i = 0; i < 4; ++i) {
        float one[4];
        s.sample(u[i], v[i], 1.3f, one);
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(one[c], quad[i][c], 1e-4f);
    }
}

TEST_F(TextureTest, MagnificationUsesTheMagFilter) {
    TextureDesc d = wrapTexture(false, gcm::TextureWrap::CLAMP_TO_EDGE, true);
    d.minFilter = gcm::TextureMinFilter::LINEAR;
    d.magFilter = gcm::TextureMagFilter::NEAREST;
    TextureSampler s = bindOk(d);
    const float u[4] = {0.3f, 0.31f, 0.3f, 0.31f}, v[4] = {0.5f, 0.5f, 0.5f, 0.5f};  // λ < 0
    float out[4][4];
    s.sampleQuad(u, v, out);
    EXPECT_NEAR(out[0][0], 20.0f, kTol);  // texel 1, not a blend
    EXPECT_EQ(s.taps(), 4u);
}

// ---- formats -----------------------------------------------------------------------------------

TEST_F(TextureTest, DecodesFloatFormats) {
    float c[4];
    // FP16 × 4, R G B A in memory order.
    const uint16_t halves[4] = {0x3C00, 0xC000, 0x3800, 0x7BFF};  // 1, −2, 0.5, 65504
    std::memcpy(at(0, 8), halves, 8);
    const uint16_t zero[4] = {0, 0, 0, 0};
    std::memcpy(at(8, 8), zero, 8);
    TextureDesc d = makeDesc(gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT, 2, 1, 16);
    d.magFilter = gcm::TextureMagFilter::NEAREST;
    TextureSampler h = bindOk(d);
    h.sample(0.25f, 0.5f, 0.0f, c);
    EXPECT_EQ(c[0], 1.0f); EXPECT_EQ(c[1], -2.0f); EXPECT_EQ(c[2], 0.5f); EXPECT_EQ(c[3], 65504.0f);
    d.magFilter = gcm::TextureMagFilter::LINEAR;
    TextureSampler hl = bindOk(d);
    hl.sample(0.5f, 0.5f, 0.0f, c);  // halfway to zero
    EXPECT_NEAR(c[0], 0.5f, kTol); EXPECT_NEAR(c[1], -1.0f, kTol); EXPECT_NEAR(c[3], 32752.0f, 1e-2f);

    // FP32 × 4.
    const float f4[4] = {1.5f, -3.25f, 1e-3f, 7.0f};
    std::memcpy(at(1024, 16), f4, 16);
    TextureDesc df = makeDesc(gcm::TextureFormat::W32_Z32_Y32_X32_FLOAT, 1, 1, 16);
    df.offset = 1024;
    TextureSampler f = bindOk(df);
    f.sample(0.5f, 0.5f, 0.0f, c);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(c[i], f4[i]);

    // X32: R, then G = B = 0, A = 1.
    putF(2048, 0.3f);
    TextureDesc dx = makeDesc(gcm::TextureFormat::X32_FLOAT, 1, 1, 4);
    dx.offset = 2048;
    TextureSampler x = bindOk(dx);
    x.sample(0.5f, 0.5f, 0.0f, c);
    EXPECT_EQ(c[0], 0.3f); EXPECT_EQ(c[1], 0.0f); EXPECT_EQ(c[2], 0.0f); EXPECT_EQ(c[3], 1.0f);
}

TEST_F(TextureTest, BorderColourIsArgb) {
    put32(0, 0xFF000000u);
    TextureDesc d = makeDesc(gcm::TextureFormat::A8R8G8B8, 1, 1, 4);
    d.wrapS = d.wrapT = gcm::TextureWrap::BORDER;
    d.borderColor = 0x40C08020u;  // A R G B
    TextureSampler s = bindOk(d);
    float c[4];
    s.sample(-1.0f, -1.0f, 0.0f, c);
    EXPECT_NEAR(c[0], 0xC0 / 255.0f, kUnorm8); EXPECT_NEAR(c[1], 0x80 / 255.0f, kUnorm8);
    EXPECT_NEAR(c[2], 0x20 / 255.0f, kUnorm8); EXPECT_NEAR(c[3], 0x40 / 255.0f, kUnorm8);
}

// ---- depth and PCF -----------------------------------------------------------------------------

namespace {
constexpr uint32_t kD24Max = (1u << 24) - 1;
uint32_t d24(double depth, uint8_t stencil = 0x5A) { return (static_cast<uint32_t>(depth * kD24Max + 0.5) << 8) | stencil; }
}  // namespace

class TexturePcf : public TextureTest {
protected:
    // 8×4 DEPTH24_D8 with a vertical edge at u = 0.5: depth 0.25 left of it, 0.75 right.
    TextureDesc edge(uint32_t zfunc) {
        for (uint32_t y = 0; y < 4; ++y)
            for (uint32_t x = 0; x < 8; ++x) put32(y * 32 + x * 4, d24(x < 4 ? 0.25 : 0.75));
        TextureDesc d = makeDesc(gcm::TextureFormat::DEPTH24_D8, 8, 4, 32);
        d.zfunc = zfunc;
        return d;
    }
};

TEST_F(TexturePcf, StepEdgeGivesZeroOneAndTheBilinearFraction) {
    const TextureDesc d = edge(gcm::TextureZfunc::LEQUAL);
    ASSERT_TRUE(d.isShadowCompare());
    TextureSampler s = bindOk(d);
    const float v = 0.5f;
    EXPECT_NEAR(s.compare(1.5f / 8, v, 0.5f), 0.0f, kTol);  // 0.5 <= 0.25 fails on the left
    EXPECT_NEAR(s.compare(6.5f / 8, v, 0.5f), 1.0f, kTol);  // 0.5 <= 0.75 passes on the right
    EXPECT_NEAR(s.compare(0.5f, v, 0.5f), 0.5f, kTol);      // on the edge: half of the footprint
    EXPECT_NEAR(s.compare(4.25f / 8, v, 0.5f), 0.75f, kTol);  // x = 3.75: ¾ on the right texel
    EXPECT_NEAR(s.compare(3.875f / 8, v, 0.5f), 0.375f, kTol);
    EXPECT_NEAR(s.compare(1.5f / 8, v, 0.2f), 1.0f, kTol);  // in front of everything
    EXPECT_NEAR(s.compare(0.5f, v, 0.9f), 0.0f, kTol);      // behind everything
    EXPECT_EQ(s.taps(), 7u * 4u);

    // The same on a quad straddling the edge.
    const float u[4] = {3.5f / 8, 4.5f / 8, 3.5f / 8, 4.5f / 8}, vq[4] = {0.375f, 0.375f, 0.625f, 0.625f};
    const float ref[4] = {0.5f, 0.5f, 0.5f, 0.5f};
    float out[4];
    s.sampleQuadCompare(u, vq, ref, out);
    EXPECT_NEAR(out[0], 0.0f, kTol); EXPECT_NEAR(out[1], 1.0f, kTol);
    EXPECT_NEAR(out[2], 0.0f, kTol); EXPECT_NEAR(out[3], 1.0f, kTol);
}

TEST_F(TexturePcf, EveryZfunc) {
    // ref = 0.25 exactly on the left texels: LESS/GREATER fail there, EQUAL passes.
    const struct { uint32_t zfunc; float left; float right; } cases[] = {
        {gcm::TextureZfunc::NEVER, 0, 0},   {gcm::TextureZfunc::LESS, 0, 1},   {gcm::TextureZfunc::EQUAL, 1, 0},
        {gcm::TextureZfunc::LEQUAL, 1, 1},  {gcm::TextureZfunc::GREATER, 0, 0}, {gcm::TextureZfunc::NOTEQUAL, 0, 1},
        {gcm::TextureZfunc::GEQUAL, 1, 0},  {gcm::TextureZfunc::ALWAYS, 1, 1},
    };
    for (const auto& c : cases) {
        TextureSampler s = bindOk(edge(c.zfunc));
        EXPECT_NEAR(s.compare(1.5f / 8, 0.5f, 0.25f), c.left, kTol) << c.zfunc;
        EXPECT_NEAR(s.compare(6.5f / 8, 0.5f, 0.25f), c.right, kTol) << c.zfunc;
    }
}

TEST_F(TexturePcf, NearestFilterComparesOneTexel) {
    TextureDesc d = edge(gcm::TextureZfunc::LEQUAL);
    d.magFilter = gcm::TextureMagFilter::NEAREST;
    TextureSampler s = bindOk(d);
    EXPECT_EQ(s.compare(0.49f, 0.5f, 0.5f), 0.0f);
    EXPECT_EQ(s.compare(0.51f, 0.5f, 0.5f), 1.0f);
    EXPECT_EQ(s.taps(), 2u);
}

TEST_F(TexturePcf, BorderIsADepthOfTheFormat) {
    TextureDesc d = edge(gcm::TextureZfunc::LEQUAL);
    d.wrapS = d.wrapT = gcm::TextureWrap::BORDER;
    d.borderColor = 0xFFFFFFFFu;  // the far plane: everything in front passes
    TextureSampler far = bindOk(d);
    EXPECT_NEAR(far.compare(-1.0f, 0.5f, 0.99f), 1.0f, kTol);
    d.borderColor = 0;
    TextureSampler near = bindOk(d);
    EXPECT_NEAR(near.compare(-1.0f, 0.5f, 0.01f), 0.0f, kTol);
}

TEST_F(TexturePcf, WithoutCompareDepthIsReadRaw) {
    TextureSampler s = bindOk(edge(gcm::TextureZfunc::NEVER));
    float c[4];
    s.sample(1.5f / 8, 0.5f, 0.0f, c);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(c[i], 0.25f, 1e-6f);  // stencil byte ignored
    s.sample(0.5f, 0.5f, 0.0f, c);
    EXPECT_NEAR(c[0], 0.5f, 1e-6f);  // filtered like any channel

    // DEPTH16.
    put16(4096, 0x8000);
    TextureDesc d16 = makeDesc(gcm::TextureFormat::DEPTH16, 1, 1, 2);
    d16.offset = 4096;
    d16.zfunc = gcm::TextureZfunc::GREATER;
    TextureSampler s16 = bindOk(d16);
    s16.sample(0.5f, 0.5f, 0.0f, c);
    EXPECT_NEAR(c[3], 32768.0f / 65535.0f, 1e-6f);
    EXPECT_EQ(s16.compare(0.5f, 0.5f, 0.6f), 1.0f);
    EXPECT_EQ(s16.compare(0.5f, 0.5f, 0.4f), 0.0f);
}

// ---- bind() validation -------------------------------------------------------------------------

TEST_F(TextureTest, BindRejectsWhatCannotBeSampled) {
    std::string error;
    auto rejects = [&](const TextureDesc& d, const std::string& needle) {
        TextureSampler s;
        error.clear();
        EXPECT_FALSE(s.bind(d, mem, &error)) << needle;
        EXPECT_FALSE(s.bound());
        EXPECT_NE(error.find(needle), std::string::npos) << "'" << error << "' lacks '" << needle << "'";
        EXPECT_NE(error.find("texture unit 3"), std::string::npos) << error;
    };
    TextureDesc ok = makeDesc(gcm::TextureFormat::A8R8G8B8, 16, 16, 64);
    ok.unit = 3;
    ASSERT_TRUE(TextureSampler().bind(ok, mem, &error)) << error;

    TextureDesc d = ok;
    d.offset = (1 << 20) - 1024;  // 16 rows of 64 bytes need 1024: fits exactly
    ASSERT_TRUE(TextureSampler().bind(d, mem, &error)) << error;
    d.offset += 4;
    rejects(d, "outside the simulated memory");
    d = ok;
    d.offset = (1 << 20) - 1024;
    d.levels = 2;  // level 1 runs past the end
    d.minFilter = gcm::TextureMinFilter::LINEAR_LINEAR;
    rejects(d, "2 levels is outside");
    d = ok;
    d.location = Location::kMain;  // nothing mapped
    rejects(d, "main memory");
    d = ok;
    d.format = gcm::TextureFormat::COMPRESSED_DXT1;
    rejects(d, "COMPRESSED_DXT1");
    rejects(d, "unsupported format");
    d = ok;
    d.linear = false;
    rejects(d, "swizzled");
    d = ok;
    d.cubemap = true;
    rejects(d, "cube");
    d = ok;
    d.dimension = 3;
    rejects(d, "dimension 3");
    d = ok;
    d.width = 0;
    rejects(d, "zero size");
    d = ok;
    d.pitch = 60;
    rejects(d, "pitch 60");
    d = ok;
    d.minFilter = gcm::TextureMinFilter::CONVOLUTION_MIN;  // a convolution kernel needs both filters
    rejects(d, "needs both CONVOLUTION_MIN and CONVOLUTION_MAG");
    d = ok;
    d.minFilter = 0;
    rejects(d, "min filter 0");
    d = ok;
    d.wrapT = 0;
    rejects(d, "wrap mode");
    d = ok;
    d.location = static_cast<Location>(0xFFFFFFFFu);  // TEXTURE_FORMAT location field 0
    rejects(d, "location 0");

    // A failed bind unbinds.
    TextureSampler s = bindOk(ok);
    d = ok;
    d.linear = false;
    EXPECT_FALSE(s.bind(d, mem, nullptr));
    EXPECT_FALSE(s.bound());
}

TEST_F(TextureTest, BindAcceptsMappedMainMemory) {
    std::vector<uint32_t> host((1 << 20) / 4 + 4);
    auto* aligned = reinterpret_cast<uint8_t*>((reinterpret_cast<uintptr_t>(host.data()) + 15) & ~uintptr_t{15});
    ASSERT_TRUE(mem.mapMainMemory(0x100000, aligned, 1 << 20).ok());
    const uint32_t texel = 0xFF336699u;
    std::memcpy(aligned + 256, &texel, 4);
    TextureDesc d = makeDesc(gcm::TextureFormat::A8R8G8B8, 1, 1, 4);
    d.location = Location::kMain;
    d.offset = 0x100000 + 256;
    TextureSampler s = bindOk(d);
    float c[4];
    s.sample(0.5f, 0.5f, 0.0f, c);
    EXPECT_NEAR(c[0], 0x33 / 255.0f, kUnorm8);
    EXPECT_NEAR(c[2], 0x99 / 255.0f, kUnorm8);
}

// The quincunx-like resolve (TEXTURE_FILTER convolution): ½ of the pixel's sample 0 and ⅛ of the
// four sample-1s diagonally around it, against hand-computed values, clamped at the edges.
TEST_F(TextureTest, QuincunxConvolutionResolvesTwoSamplesPerPixel) {
    // 4×3 pixels, 2 samples each (8×3 texels). Sample 0 red = 16·(x + 4y), sample 1 red = 200 + x + 4y.
    constexpr uint32_t kPixelsX = 4, kPixelsY = 3, kPitch = kPixelsX * 2 * 4;
    for (uint32_t y = 0; y < kPixelsY; ++y)
        for (uint32_t x = 0; x < kPixelsX; ++x) {
            const uint32_t i = x + 4 * y;
            put32(y * kPitch + (2 * x) * 4, 0xFF000000u | (16 * i) << 16);
            put32(y * kPitch + (2 * x + 1) * 4, 0xFF000000u | (200 + i) << 16);
        }
    TextureDesc d = makeDesc(gcm::TextureFormat::A8R8G8B8, kPixelsX * 2, kPixelsY, kPitch);
    d.minFilter = gcm::TextureMinFilter::CONVOLUTION_MIN;
    d.magFilter = gcm::TextureMagFilter::CONVOLUTION_MAG;
    d.convolution = gcm::TextureConvolution::QUINCUNX;
    TextureSampler s = bindOk(d);
    auto s0 = [](int x, int y) { return 16.0f * static_cast<float>(x + 4 * y) / 255.0f; };
    auto s1 = [](int x, int y) { return (200.0f + static_cast<float>(x + 4 * y)) / 255.0f; };
    auto clampX = [](int x) { return std::clamp(x, 0, 3); };
    auto clampY = [](int y) { return std::clamp(y, 0, 2); };
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 4; ++x) {
            const float u = (static_cast<float>(x) + 0.5f) / 4.0f, v = (static_cast<float>(y) + 0.5f) / 3.0f;
            float out[4];
            s.sample(u, v, 0.0f, out);
            const float expect = 0.5f * s0(x, y) + 0.125f * (s1(x, y) + s1(clampX(x - 1), y) + s1(x, clampY(y - 1)) +
                                                             s1(clampX(x - 1), clampY(y - 1)));
            EXPECT_NEAR(out[0], expect, kTol) << x << "," << y;
            EXPECT_NEAR(out[3], 1.0f, kTol);
        }
    // QUINCUNX_ALT takes the sample-1s to the right and below.
    d.convolution = gcm::TextureConvolution::QUINCUNX_ALT;
    TextureSampler alt = bindOk(d);
    float out[4];
    alt.sample(1.5f / 4.0f, 0.5f / 3.0f, 0.0f, out);
    EXPECT_NEAR(out[0], 0.5f * s0(1, 0) + 0.125f * (s1(1, 0) + s1(2, 0) + s1(1, 1) + s1(2, 1)), kTol);
    // A quad gives each pixel its own kernel, and counts 5 taps a pixel.
    const float qu[4] = {0.5f / 4, 1.5f / 4, 0.5f / 4, 1.5f / 4}, qv[4] = {0.5f / 3, 0.5f / 3, 1.5f / 3, 1.5f / 3};
    float quad[4][4];
    alt.resetTaps();
    alt.sampleQuad(qu, qv, quad);
    EXPECT_EQ(alt.taps(), 20u);
    alt.sample(qu[3], qv[3], 0.0f, out);
    EXPECT_NEAR(quad[3][0], out[0], kTol);
}

TEST_F(TextureTest, ConvolutionFiltersOutsideTheResolveAreRefused) {
    TextureDesc d = makeDesc(gcm::TextureFormat::A8R8G8B8, 8, 2, 32);
    d.minFilter = gcm::TextureMinFilter::CONVOLUTION_MIN;
    d.magFilter = gcm::TextureMagFilter::CONVOLUTION_MAG;
    TextureSampler s;
    std::string error;
    d.convolution = gcm::TextureConvolution::GAUSSIAN;
    EXPECT_FALSE(s.bind(d, mem, &error));
    EXPECT_NE(error.find("GAUSSIAN is not"), std::string::npos) << error;
    d.convolution = gcm::TextureConvolution::QUINCUNX;
    d.magFilter = gcm::TextureMagFilter::LINEAR;
    EXPECT_FALSE(s.bind(d, mem, &error));
    EXPECT_NE(error.find("both"), std::string::npos) << error;
    d.magFilter = gcm::TextureMagFilter::CONVOLUTION_MAG;
    d.width = 7;
    EXPECT_FALSE(s.bind(d, mem, &error));
    d = makeDesc(gcm::TextureFormat::X32_FLOAT, 8, 2, 32);
    d.minFilter = gcm::TextureMinFilter::CONVOLUTION_MIN;
    d.magFilter = gcm::TextureMagFilter::CONVOLUTION_MAG;
    d.convolution = gcm::TextureConvolution::QUINCUNX;
    EXPECT_FALSE(s.bind(d, mem, &error));
    EXPECT_NE(error.find("A8R8G8B8"), std::string::npos) << error;
}
