// The NV3089 scaled-image blit: register decoding, MSAA resolves (FOH box averages), ZOH
// downsamples, clipping, edge clamping, and the bounds and format checks that run before any write.
#include "blit.h"

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cmdbuf/args.h"
#include "cmdbuf/method.h"

using namespace cf::gpu;
namespace gcm = cmdbuf::gcm;
namespace args = cmdbuf::args;
using cmdbuf::Method;

namespace {

constexpr uint32_t kMemBytes = 1 << 20;
constexpr uint32_t kSrc = 0x1000, kDst = 0x8000;

class BlitTest : public ::testing::Test {
protected:
    RsxMemory mem{kMemBytes};
    std::vector<uint32_t> regs = std::vector<uint32_t>(cmdbuf::kRegisterSlots, 0);

    void set(Method m, uint32_t value) { regs[cmdbuf::methodInfo(m).address(0) / 4] = value; }
    void put(uint32_t offset, uint32_t v) { std::memcpy(mem.translate(Location::kLocal, offset, 4), &v, 4); }
    uint32_t get(uint32_t offset) {
        uint32_t v;
        std::memcpy(&v, mem.translate(Location::kLocal, offset, 4), 4);
        return v;
    }

    // libgcm's cellGcmSetTransferImage-style programming: a srcW × srcH A8R8G8B8 image at kSrc
    // scaled into outW × outH at kDst (pitch dstPitch), clip = the output rectangle.
    void program(uint32_t srcW, uint32_t srcH, uint32_t outW, uint32_t outH, bool foh, uint32_t dstPitch = 256) {
        set(Method::NV3089_SET_CONTEXT_DMA_IMAGE, gcm::ContextDma::MEMORY_FRAME_BUFFER);
        set(Method::NV3089_SET_CONTEXT_SURFACE, gcm::ContextSurface::SURFACE2D);
        set(Method::NV3089_SET_COLOR_FORMAT, gcm::TransferScaleFormat::A8R8G8B8);
        set(Method::NV3089_SET_OPERATION, gcm::TransferOperation::SRCCOPY);
        set(Method::NV3089_CLIP_POINT, args::NV3089_CLIP_POINT{.x = 0, .y = 0}.pack());
        set(Method::NV3089_CLIP_SIZE, args::NV3089_CLIP_SIZE{.width = outW, .height = outH}.pack());
        set(Method::NV3089_IMAGE_OUT_POINT, args::NV3089_IMAGE_OUT_POINT{.x = 0, .y = 0}.pack());
        set(Method::NV3089_IMAGE_OUT_SIZE, args::NV3089_IMAGE_OUT_SIZE{.width = outW, .height = outH}.pack());
        set(Method::NV3089_DS_DX, static_cast<uint32_t>((uint64_t{srcW} << 20) / outW));
        set(Method::NV3089_DT_DY, static_cast<uint32_t>((uint64_t{srcH} << 20) / outH));
        set(Method::NV3089_IMAGE_IN_SIZE, args::NV3089_IMAGE_IN_SIZE{.width = srcW, .height = srcH}.pack());
        set(Method::NV3089_IMAGE_IN_FORMAT,
            args::NV3089_IMAGE_IN_FORMAT{.pitch = srcW * 4, .origin = gcm::TransferOrigin::CORNER,
                                         .interpolator = foh ? gcm::TransferInterpolator::FOH : gcm::TransferInterpolator::ZOH}
                .pack());
        set(Method::NV3089_IMAGE_IN_OFFSET, kSrc);
        set(Method::NV3089_IMAGE_IN, args::NV3089_IMAGE_IN{.x = 0, .y = 0}.pack());
        set(Method::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN, gcm::ContextDma::MEMORY_FRAME_BUFFER);
        set(Method::NV3062_SET_COLOR_FORMAT, gcm::Surface2dFormat::A8R8G8B8);
        set(Method::NV3062_SET_PITCH, args::NV3062_SET_PITCH{.source = srcW * 4, .destin = dstPitch}.pack());
        set(Method::NV3062_SET_OFFSET_DESTIN, kDst);
    }
    BlitResult run() { return executeBlit(BlitState::fromRegisters(regs.data()), mem); }
};

int channel(uint32_t c, int shift) { return static_cast<int>((c >> shift) & 0xFF); }

// Per-channel comparison with an explicit tolerance in 8-bit steps.
::testing::AssertionResult near(uint32_t actual, uint32_t expected, int tolerance) {
    for (int shift = 0; shift < 32; shift += 8)
        if (std::abs(channel(actual, shift) - channel(expected, shift)) > tolerance)
            return ::testing::AssertionFailure() << std::hex << "0x" << actual << " vs 0x" << expected << " (byte "
                                                 << std::dec << shift / 8 << ", tolerance " << tolerance << ")";
    return ::testing::AssertionSuccess();
}

}  // namespace

TEST_F(BlitTest, DecodesRegisters) {
    program(64, 32, 32, 16, true, 512);
    set(Method::NV3089_IMAGE_IN, args::NV3089_IMAGE_IN{.x = 24, .y = 8}.pack());  // 1.5, 0.5
    set(Method::NV3089_CLIP_POINT, args::NV3089_CLIP_POINT{.x = 3, .y = 4}.pack());
    set(Method::NV3089_CLIP_SIZE, args::NV3089_CLIP_SIZE{.width = 5, .height = 6}.pack());
    set(Method::NV3089_IMAGE_OUT_POINT, args::NV3089_IMAGE_OUT_POINT{.x = 7, .y = 8}.pack());
    set(Method::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN, gcm::ContextDma::MEMORY_HOST_BUFFER);
    const BlitState b = BlitState::fromRegisters(regs.data());
    EXPECT_EQ(b.srcLocation, Location::kLocal);
    EXPECT_EQ(b.dstLocation, Location::kMain);
    EXPECT_EQ(b.srcOffset, kSrc);
    EXPECT_EQ(b.srcPitch, 256u);
    EXPECT_EQ(b.srcWidth, 64u);
    EXPECT_EQ(b.srcHeight, 32u);
    EXPECT_EQ(b.srcFormat, gcm::TransferScaleFormat::A8R8G8B8);
    EXPECT_FLOAT_EQ(b.inX, 1.5f);
    EXPECT_FLOAT_EQ(b.inY, 0.5f);
    EXPECT_DOUBLE_EQ(b.dsdx, 2.0);
    EXPECT_DOUBLE_EQ(b.dtdy, 2.0);
    EXPECT_TRUE(b.bilinear);
    EXPECT_EQ(b.clipX, 3u); EXPECT_EQ(b.clipY, 4u); EXPECT_EQ(b.clipW, 5u); EXPECT_EQ(b.clipH, 6u);
    EXPECT_EQ(b.outX, 7u); EXPECT_EQ(b.outY, 8u); EXPECT_EQ(b.outW, 32u); EXPECT_EQ(b.outH, 16u);
    EXPECT_EQ(b.dstOffset, kDst);
    EXPECT_EQ(b.dstPitch, 512u);
    EXPECT_EQ(b.dstFormat, gcm::Surface2dFormat::A8R8G8B8);
    EXPECT_EQ(b.contextSurface, gcm::ContextSurface::SURFACE2D);
    EXPECT_EQ(b.operation, gcm::TransferOperation::SRCCOPY);
}

// DIAGONAL_CENTERED_2 stores 2 samples as 2×1: a 2:1 FOH step in x is their box average.
TEST_F(BlitTest, FohResolvesTwoSamplesByBoxAverage) {
    const uint32_t samples[2][4] = {{0x80FF0010u, 0x00000030u, 0xFFFFFFFFu, 0xFF000000u},
                                    {0x10203040u, 0x30405060u, 0x00000000u, 0x02020202u}};
    for (uint32_t y = 0; y < 2; ++y)
        for (uint32_t x = 0; x < 4; ++x) put(kSrc + y * 16 + x * 4, samples[y][x]);
    program(4, 2, 2, 2, true);
    const BlitResult r = run();
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.pixels, 4u);
    EXPECT_TRUE(near(get(kDst + 0), 0x40800020u, 0));    // (0xFF + 0) / 2 = 127.5 rounds to 0x80
    EXPECT_TRUE(near(get(kDst + 4), 0xFF808080u, 0));
    EXPECT_TRUE(near(get(kDst + 256), 0x20304050u, 0));
    EXPECT_TRUE(near(get(kDst + 260), 0x01010101u, 0));
}

// SQUARE_*_4 stores 4 samples as 2×2: 2:1 in both axes is the 4-sample average, for any image.
TEST_F(BlitTest, FohResolvesFourSamplesByBoxAverage) {
    constexpr uint32_t kW = 16, kH = 8;
    std::mt19937 rng(7);
    std::vector<uint32_t> src(kW * kH);
    for (uint32_t i = 0; i < kW * kH; ++i) put(kSrc + i * 4, src[i] = rng());
    program(kW, kH, kW / 2, kH / 2, true);
    const BlitResult r = run();
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.pixels, uint64_t{kW / 2 * kH / 2});
    for (uint32_t y = 0; y < kH / 2; ++y)
        for (uint32_t x = 0; x < kW / 2; ++x) {
            const uint32_t out = get(kDst + y * 256 + x * 4);
            for (int shift = 0; shift < 32; shift += 8) {
                const double mean = (channel(src[2 * y * kW + 2 * x], shift) + channel(src[2 * y * kW + 2 * x + 1], shift) +
                                     channel(src[(2 * y + 1) * kW + 2 * x], shift) +
                                     channel(src[(2 * y + 1) * kW + 2 * x + 1], shift)) / 4.0;
                EXPECT_LE(std::abs(channel(out, shift) - mean), 0.5 + 1e-9) << x << "," << y << " byte " << shift / 8;
            }
        }
}

TEST_F(BlitTest, ZohDownsamplePicksNearest) {
    for (uint32_t y = 0; y < 4; ++y)
        for (uint32_t x = 0; x < 4; ++x) put(kSrc + y * 16 + x * 4, 0xFF000000u | (y << 8) | x);
    program(4, 4, 2, 2, false);
    ASSERT_TRUE(run().ok);
    // s = (x + 0.5) · 2 − 0.5 = 2x + 0.5: the tie goes to the right (floor(s + 0.5) = 2x + 1).
    for (uint32_t y = 0; y < 2; ++y)
        for (uint32_t x = 0; x < 2; ++x)
            EXPECT_EQ(get(kDst + y * 256 + x * 4), 0xFF000000u | ((2 * y + 1) << 8) | (2 * x + 1)) << x << "," << y;

    // 1:1 ZOH is an exact copy.
    program(4, 4, 4, 4, false);
    ASSERT_TRUE(run().ok);
    for (uint32_t y = 0; y < 4; ++y)
        for (uint32_t x = 0; x < 4; ++x) EXPECT_EQ(get(kDst + y * 256 + x * 4), get(kSrc + y * 16 + x * 4));
}

TEST_F(BlitTest, ClipRectangleIsHonoured) {
    for (uint32_t i = 0; i < 16; ++i) put(kSrc + i * 4, 0xFF000000u | i);
    for (uint32_t y = 0; y < 4; ++y)
        for (uint32_t x = 0; x < 6; ++x) put(kDst + y * 256 + x * 4, 0xDEADBEEFu);
    program(4, 4, 4, 4, false);
    set(Method::NV3089_CLIP_POINT, args::NV3089_CLIP_POINT{.x = 1, .y = 1}.pack());
    set(Method::NV3089_CLIP_SIZE, args::NV3089_CLIP_SIZE{.width = 2, .height = 2}.pack());
    const BlitResult r = run();
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.pixels, 4u);
    for (uint32_t y = 0; y < 4; ++y)
        for (uint32_t x = 0; x < 6; ++x) {
            const bool inside = x >= 1 && x < 3 && y >= 1 && y < 3;
            // The clip masks, it does not move: pixel (x, y) still reads source (x, y).
            EXPECT_EQ(get(kDst + y * 256 + x * 4), inside ? 0xFF000000u | (y * 4 + x) : 0xDEADBEEFu) << x << "," << y;
        }

    // A clip that misses the output rectangle writes nothing and succeeds.
    set(Method::NV3089_CLIP_POINT, args::NV3089_CLIP_POINT{.x = 100, .y = 0}.pack());
    const BlitResult none = run();
    EXPECT_TRUE(none.ok);
    EXPECT_EQ(none.pixels, 0u);
}

TEST_F(BlitTest, FohClampsToTheSourceEdges) {
    put(kSrc + 0, 0xFF000000u);
    put(kSrc + 4, 0xFF0000FFu);
    program(2, 1, 4, 1, true);  // 2× upscale: s = (x + 0.5) / 2 − 0.5 = −0.25, 0.25, 0.75, 1.25
    ASSERT_TRUE(run().ok);
    EXPECT_TRUE(near(get(kDst + 0), 0xFF000000u, 0));   // clamped: texel 0 only
    EXPECT_TRUE(near(get(kDst + 4), 0xFF000040u, 0));   // 0.25 · 255 = 63.75 → 64
    EXPECT_TRUE(near(get(kDst + 8), 0xFF0000BFu, 0));   // 191.25 → 191
    EXPECT_TRUE(near(get(kDst + 12), 0xFF0000FFu, 0));  // clamped: texel 1 only
}

TEST_F(BlitTest, ImageInPointOffsetsTheSource) {
    for (uint32_t x = 0; x < 4; ++x) put(kSrc + x * 4, 0xFF000000u | x);
    program(4, 1, 2, 1, false);
    set(Method::NV3089_DS_DX, 1u << 20);
    set(Method::NV3089_IMAGE_IN, args::NV3089_IMAGE_IN{.x = 2 * 16, .y = 0}.pack());  // start at source x = 2
    ASSERT_TRUE(run().ok);
    EXPECT_EQ(get(kDst + 0), 0xFF000002u);
    EXPECT_EQ(get(kDst + 4), 0xFF000003u);
}

TEST_F(BlitTest, OutOfRangeDestinationIsRejectedWithNothingWritten) {
    for (uint32_t i = 0; i < 16; ++i) put(kSrc + i * 4, 0xFF112233u);
    program(4, 4, 4, 4, false);
    // Rows 0..2 fit, row 3 runs 4 bytes past the end of local memory.
    const uint32_t dst = kMemBytes - 3 * 256 - 12;
    set(Method::NV3062_SET_OFFSET_DESTIN, dst);
    std::vector<uint8_t> before(kMemBytes);
    std::memcpy(before.data(), mem.translate(Location::kLocal, 0, kMemBytes), kMemBytes);
    const BlitResult r = run();
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.pixels, 0u);
    EXPECT_NE(r.error.find("destination local memory"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("outside"), std::string::npos) << r.error;
    EXPECT_EQ(std::memcmp(before.data(), mem.translate(Location::kLocal, 0, kMemBytes), kMemBytes), 0);

    // The same destination with one row fewer fits exactly.
    set(Method::NV3089_IMAGE_OUT_SIZE, args::NV3089_IMAGE_OUT_SIZE{.width = 4, .height = 3}.pack());
    set(Method::NV3089_CLIP_SIZE, args::NV3089_CLIP_SIZE{.width = 4, .height = 3}.pack());
    set(Method::NV3062_SET_OFFSET_DESTIN, kMemBytes - 2 * 256 - 16);
    const BlitResult fits = run();
    EXPECT_TRUE(fits.ok) << fits.error;
    EXPECT_EQ(get(kMemBytes - 4), 0xFF112233u);
}

TEST_F(BlitTest, OutOfRangeSourceIsRejected) {
    program(4, 4, 4, 4, false);
    set(Method::NV3089_IMAGE_IN_OFFSET, kMemBytes - 60);  // 64 bytes needed
    const BlitResult r = run();
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("source local memory"), std::string::npos) << r.error;
    // Main memory that is not mapped.
    program(4, 4, 4, 4, false);
    set(Method::NV3089_SET_CONTEXT_DMA_IMAGE, gcm::ContextDma::MEMORY_HOST_BUFFER);
    const BlitResult m = run();
    EXPECT_FALSE(m.ok);
    EXPECT_NE(m.error.find("source main memory"), std::string::npos) << m.error;
}

TEST_F(BlitTest, RejectsWhatItCannotDo) {
    auto rejects = [&](const std::string& needle) {
        const BlitResult r = run();
        EXPECT_FALSE(r.ok) << needle;
        EXPECT_NE(r.error.find(needle), std::string::npos) << "'" << r.error << "' lacks '" << needle << "'";
        program(4, 4, 4, 4, true);
    };
    program(4, 4, 4, 4, true);
    ASSERT_TRUE(run().ok);
    set(Method::NV3089_SET_COLOR_FORMAT, gcm::TransferScaleFormat::R5G6B5);
    rejects("source format R5G6B5");
    set(Method::NV3062_SET_COLOR_FORMAT, gcm::Surface2dFormat::Y32);
    rejects("destination format Y32");
    set(Method::NV3089_SET_CONTEXT_DMA_IMAGE, 0x12345678u);
    rejects("source context DMA 0x12345678");
    set(Method::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN, 0);
    rejects("destination context DMA 0x0");
    set(Method::NV3089_SET_CONTEXT_SURFACE, gcm::ContextSurface::SWIZZLE2D);
    rejects("SWIZZLE2D");
    set(Method::NV3089_SET_OPERATION, gcm::TransferOperation::BLEND_AND);
    rejects("operation BLEND_AND");
    set(Method::NV3062_SET_OFFSET_DESTIN, kSrc + 8);
    rejects("overlap");
    set(Method::NV3089_IMAGE_IN_SIZE, 0);
    rejects("empty");
    set(Method::NV3062_SET_PITCH, args::NV3062_SET_PITCH{.source = 16, .destin = 8}.pack());
    rejects("destination pitch 8");
}

TEST_F(BlitTest, X8SourceIsOpaqueAndMainMemoryWorks) {
    std::vector<uint32_t> host(kMemBytes / 4 + 4, 0);
    auto* aligned = reinterpret_cast<uint8_t*>((reinterpret_cast<uintptr_t>(host.data()) + 15) & ~uintptr_t{15});
    ASSERT_TRUE(mem.mapMainMemory(0x200000, aligned, kMemBytes).ok());
    put(kSrc, 0x00123456u);
    program(1, 1, 1, 1, false);
    set(Method::NV3089_SET_COLOR_FORMAT, gcm::TransferScaleFormat::X8R8G8B8);
    set(Method::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN, gcm::ContextDma::MEMORY_HOST_BUFFER);
    set(Method::NV3062_SET_OFFSET_DESTIN, 0x200000 + 64);
    const BlitResult r = run();
    ASSERT_TRUE(r.ok) << r.error;
    uint32_t out;
    std::memcpy(&out, aligned + 64, 4);
    EXPECT_EQ(out, 0xFF123456u);
}

// The SPU post-processing handoff's two copies (docs/RENDERER.md "Post chain: film grain on the
// SPUs"): a 1:1 ZOH blit from local memory into pitched main memory (MEMORY_HOST_BUFFER) and back
// moves every byte exactly and writes nothing past each row's pixels.
TEST_F(BlitTest, OneToOneCopyToMainMemoryAndBackIsExact) {
    constexpr uint32_t W = 37, H = 5, kPitch = 256, kIo = 0x300000;
    std::vector<uint32_t> host(kMemBytes / 4 + 4, 0xDEADBEEFu);
    auto* aligned = reinterpret_cast<uint8_t*>((reinterpret_cast<uintptr_t>(host.data()) + 15) & ~uintptr_t{15});
    ASSERT_TRUE(mem.mapMainMemory(kIo, aligned, kMemBytes).ok());
    std::mt19937 rng(5);
    for (uint32_t i = 0; i < W * H; ++i) put(kSrc + i * 4, static_cast<uint32_t>(rng()));
    program(W, H, W, H, false, kPitch);
    set(Method::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN, gcm::ContextDma::MEMORY_HOST_BUFFER);
    set(Method::NV3062_SET_OFFSET_DESTIN, kIo);
    BlitResult r = run();
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.pixels, uint64_t{W} * H);
    for (uint32_t y = 0; y < H; ++y) {
        for (uint32_t x = 0; x < W; ++x) {
            uint32_t v;
            std::memcpy(&v, aligned + y * kPitch + x * 4, 4);
            ASSERT_EQ(v, get(kSrc + (y * W + x) * 4)) << x << ", " << y;
        }
        uint32_t pad;
        std::memcpy(&pad, aligned + y * kPitch + W * 4, 4);
        EXPECT_EQ(pad, 0xDEADBEEFu) << "row " << y << ": the pitch's padding is not the image's";
    }
    // And back: main memory (pitch 256) into local memory at kDst (pitch W · 4).
    program(W, H, W, H, false, W * 4);
    set(Method::NV3089_SET_CONTEXT_DMA_IMAGE, gcm::ContextDma::MEMORY_HOST_BUFFER);
    set(Method::NV3089_IMAGE_IN_OFFSET, kIo);
    set(Method::NV3089_IMAGE_IN_FORMAT, args::NV3089_IMAGE_IN_FORMAT{.pitch = kPitch, .origin = gcm::TransferOrigin::CORNER,
                                                                     .interpolator = gcm::TransferInterpolator::ZOH}
                                            .pack());
    r = run();
    ASSERT_TRUE(r.ok) << r.error;
    for (uint32_t i = 0; i < W * H; ++i) ASSERT_EQ(get(kDst + i * 4), get(kSrc + i * 4)) << "pixel " << i;
}
