// Bit layouts against words written out by hand from the hardware documentation
// (envytools dma-pusher.rst, PS3-FACTS.md, libgcm's cellGcmSet* encodings). A wrong shift fails.
#include <gtest/gtest.h>

#include "cmdbuf/args.h"
#include "cmdbuf/method.h"
#include "cmdbuf/words.h"

using namespace cmdbuf;
namespace g = cmdbuf::gcm;

TEST(Words, MethodHeaders) {
    EXPECT_EQ(methodHeader(0x0384, 1), 0x00040384u);          // count 1 at bit 18
    EXPECT_EQ(methodHeader(0x1F00, 32), 0x00801F00u);         // 32 << 18
    EXPECT_EQ(methodHeader(0x0000, 0x7FF), 0x1FFC0000u);      // 11-bit count, bits 28:18
    EXPECT_EQ(nonIncreasingHeader(0x1814, 3), 0x400C1814u);   // 0x40000000 flag
    EXPECT_EQ(methodHeader(0xC300, 1), 0x0004C300u);          // subchannel 6 in bits 15:13
    EXPECT_EQ(headerSubchannel(0x0004C300u), 6u);
    EXPECT_EQ(headerCount(0x1FFC0000u), 0x7FFu);
}

TEST(Words, FlowWords) {
    EXPECT_EQ(oldJumpWord(0x00000100), 0x20000100u);
    EXPECT_EQ(oldJumpWord(0x0FFFFFFC), 0x2FFFFFFCu);
    EXPECT_EQ(newJumpWord(0x00000100), 0x00000101u);
    EXPECT_EQ(callWord(0x00000100), 0x00000102u);
    EXPECT_EQ(kReturnWord, 0x00020000u);
}

TEST(Words, Classification) {
    EXPECT_EQ(classifyWord(0x00000000u), WordType::kIncreasingMethod);  // NOP: count 0
    EXPECT_EQ(classifyWord(0x00040384u), WordType::kIncreasingMethod);
    EXPECT_EQ(classifyWord(0x400C1814u), WordType::kNonIncreasingMethod);
    EXPECT_EQ(classifyWord(0x20000100u), WordType::kOldJump);
    EXPECT_EQ(classifyWord(0x00000101u), WordType::kNewJump);
    EXPECT_EQ(classifyWord(0x00000102u), WordType::kCall);
    EXPECT_EQ(classifyWord(0x00020000u), WordType::kReturn);
    EXPECT_EQ(classifyWord(0x00010000u), WordType::kInvalid);  // bit 16: reserved
    EXPECT_EQ(classifyWord(0x80040384u), WordType::kInvalid);  // bit 31: reserved
    EXPECT_EQ(classifyWord(0x00020004u), WordType::kInvalid);  // not exactly RETURN
    EXPECT_EQ(jumpTarget(0x20000100u), 0x100u);
    EXPECT_EQ(jumpTarget(0xE0000102u), 0x00000100u);  // CALL ignores the top three bits
}

TEST(Offsets, MatchTheHardware) {
    // PS3-FACTS.md, from RPCS3 gcm_enums.h / PSL1GHT.
    auto off = [](Method m) { return methodInfo(m).offset; };
    EXPECT_EQ(off(Method::NV406E_SET_REFERENCE), 0x0050);
    EXPECT_EQ(off(Method::NV406E_SEMAPHORE_OFFSET), 0x0064);
    EXPECT_EQ(off(Method::NV406E_SEMAPHORE_ACQUIRE), 0x0068);
    EXPECT_EQ(off(Method::NV406E_SEMAPHORE_RELEASE), 0x006C);
    EXPECT_EQ(off(Method::NV4097_SET_CONTEXT_DMA_SEMAPHORE), 0x01A4);
    EXPECT_EQ(off(Method::NV4097_SET_SEMAPHORE_OFFSET), 0x1D6C);
    EXPECT_EQ(off(Method::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE), 0x1D70);
    EXPECT_EQ(off(Method::NV4097_TEXTURE_READ_SEMAPHORE_RELEASE), 0x1D74);
    EXPECT_EQ(off(Method::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE), 0x17CC);
    EXPECT_EQ(off(Method::NV4097_CLEAR_REPORT_VALUE), 0x17C8);
    EXPECT_EQ(off(Method::NV4097_GET_REPORT), 0x1800);
    EXPECT_EQ(off(Method::NV4097_SET_RENDER_ENABLE), 0x1E98);
    EXPECT_EQ(off(Method::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE), 0x0380);
    EXPECT_EQ(off(Method::NV4097_SET_DEPTH_BOUNDS_MIN), 0x0384);
    EXPECT_EQ(off(Method::NV4097_SET_DEPTH_BOUNDS_MAX), 0x0388);
    EXPECT_EQ(off(Method::NV4097_SET_SURFACE_FORMAT), 0x0208);
    EXPECT_EQ(off(Method::NV4097_SET_SURFACE_COLOR_TARGET), 0x0220);
    EXPECT_EQ(off(Method::NV4097_SET_COLOR_MASK), 0x0324);
    EXPECT_EQ(off(Method::NV4097_SET_COLOR_MASK_MRT), 0x0370);
    EXPECT_EQ(off(Method::NV4097_SET_BLEND_ENABLE_MRT), 0x036C);
    EXPECT_EQ(off(Method::NV4097_SET_STENCIL_TEST_ENABLE), 0x0328);
    EXPECT_EQ(off(Method::NV4097_SET_BACK_STENCIL_OP_ZPASS), 0x0364);
    EXPECT_EQ(off(Method::NV4097_SET_DEPTH_FUNC), 0x0A6C);
    EXPECT_EQ(off(Method::NV4097_SET_DEPTH_MASK), 0x0A70);
    EXPECT_EQ(off(Method::NV4097_SET_DEPTH_TEST_ENABLE), 0x0A74);
    EXPECT_EQ(off(Method::NV4097_SET_CULL_FACE), 0x1830);
    EXPECT_EQ(off(Method::NV4097_SET_FRONT_FACE), 0x1834);
    EXPECT_EQ(off(Method::NV4097_SET_CULL_FACE_ENABLE), 0x183C);
    EXPECT_EQ(off(Method::NV4097_SET_SHADER_PROGRAM), 0x08E4);
    EXPECT_EQ(off(Method::NV4097_SET_SHADER_CONTROL), 0x1D60);
    EXPECT_EQ(off(Method::NV4097_SET_TRANSFORM_PROGRAM_LOAD), 0x1E9C);
    EXPECT_EQ(off(Method::NV4097_SET_TRANSFORM_PROGRAM_START), 0x1EA0);
    EXPECT_EQ(off(Method::NV4097_SET_TRANSFORM_CONSTANT_LOAD), 0x1EFC);
    EXPECT_EQ(off(Method::NV4097_SET_TRANSFORM_CONSTANT), 0x1F00);
    EXPECT_EQ(off(Method::NV4097_SET_BEGIN_END), 0x1808);
    EXPECT_EQ(off(Method::NV4097_DRAW_ARRAYS), 0x1814);
    EXPECT_EQ(off(Method::NV4097_DRAW_INDEX_ARRAY), 0x1824);
    EXPECT_EQ(off(Method::NV4097_SET_INDEX_ARRAY_ADDRESS), 0x181C);
    EXPECT_EQ(off(Method::NV4097_SET_INDEX_ARRAY_DMA), 0x1820);
    EXPECT_EQ(off(Method::NV4097_ARRAY_ELEMENT16), 0x180C);
    EXPECT_EQ(off(Method::NV4097_ARRAY_ELEMENT32), 0x1810);
    EXPECT_EQ(off(Method::NV4097_INLINE_ARRAY), 0x1818);
    EXPECT_EQ(off(Method::NV4097_CLEAR_SURFACE), 0x1D94);
    EXPECT_EQ(off(Method::NV4097_SET_ZSTENCIL_CLEAR_VALUE), 0x1D8C);
    EXPECT_EQ(off(Method::NV4097_SET_COLOR_CLEAR_VALUE), 0x1D90);
    EXPECT_EQ(off(Method::NV4097_SET_ANTI_ALIASING_CONTROL), 0x1D7C);
    EXPECT_EQ(off(Method::NV3089_IMAGE_IN_OFFSET), 0xC408);
    EXPECT_EQ(off(Method::NV3062_SET_OFFSET_DESTIN), 0x630C);
}

TEST(Offsets, ArraysUseTheirStride) {
    EXPECT_EQ(methodInfo(Method::NV4097_SET_TEXTURE_OFFSET).address(3), 0x1A60u);   // 0x1A00 + 3 * 0x20
    EXPECT_EQ(methodInfo(Method::NV4097_SET_TEXTURE_ADDRESS).address(15), 0x1BE8u);
    EXPECT_EQ(methodInfo(Method::NV4097_SET_TEXTURE_CONTROL3).address(2), 0x1848u);
    EXPECT_EQ(methodInfo(Method::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT).address(15), 0x177Cu);
    EXPECT_EQ(methodInfo(Method::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET).address(1), 0x1684u);
    EXPECT_EQ(methodInfo(Method::NV4097_SET_TRANSFORM_CONSTANT).count, 32);
}

TEST(Fields, PackToLibgcmWords) {
    // cellGcmSetSurface: A8R8G8B8, Z24S8, pitch layout, 2x diagonal AA, 2048x1024 (log2 11, 10).
    EXPECT_EQ((args::NV4097_SET_SURFACE_FORMAT{.color = g::SurfaceColorFormat::A8R8G8B8,
                                                .depth = g::SurfaceDepthFormat::Z24S8,
                                                .type = g::SurfaceType::PITCH,
                                                .antialias = g::SurfaceAntialias::DIAGONAL_CENTERED_2,
                                                .log2width = 11,
                                                .log2height = 10}
                   .pack()),
              0x0A0B3148u);
    EXPECT_EQ((args::NV4097_SET_RENDER_ENABLE{.mode = g::RenderEnableMode::conditional, .report = 0x40}.pack()),
              0x02000040u);
    EXPECT_EQ((args::NV4097_DRAW_ARRAYS{.first = 0, .count = 256}.pack()), 0xFF000000u);
    EXPECT_EQ((args::NV4097_DRAW_ARRAYS{.first = 36, .count = 3}.pack()), 0x02000024u);
    EXPECT_EQ((args::NV4097_SET_ZSTENCIL_CLEAR_VALUE{.stencil = 0, .depth = 0xFFFFFF}.pack()), 0xFFFFFF00u);
    EXPECT_EQ((args::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}.pack()), 0x01010101u);
    EXPECT_EQ((args::NV4097_SET_COLOR_MASK_MRT{.mrt1_a = true, .mrt2_b = true}.pack()), 0x00000810u);
    EXPECT_EQ((args::NV4097_SET_SHADER_PROGRAM{.location = g::LocationPlus1::LOCAL, .offset = 0x1000}.pack()),
              0x00001001u);
    EXPECT_EQ((args::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.25f}.pack()), 0x3E800000u);
    EXPECT_EQ((args::NV4097_GET_REPORT{.offset = 0x20, .type = g::ReportType::ZPASS_PIXEL_CNT}.pack()), 0x01000020u);
    EXPECT_EQ((args::NV4097_CLEAR_SURFACE{.z = true, .s = true, .r = true, .g = true, .b = true, .a = true}.pack()),
              0xF3u);
    EXPECT_EQ((args::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = g::VertexType::F, .size = 3, .stride = 12,
                                                          .frequency = 0}
                   .pack()),
              0x00000C32u);
    EXPECT_EQ((args::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = 0x100000, .location = g::Location::MAIN}.pack()),
              0x80100000u);
    EXPECT_EQ((args::NV4097_SET_TEXTURE_ADDRESS{.wrap_s = g::TextureWrap::CLAMP_TO_EDGE,
                                                 .wrap_t = g::TextureWrap::CLAMP_TO_EDGE,
                                                 .wrap_r = g::TextureWrap::CLAMP_TO_EDGE,
                                                 .zfunc = g::TextureZfunc::LEQUAL}
                   .pack()),
              0x30030303u);
    EXPECT_EQ((args::NV4097_SET_TEXTURE_FORMAT{.location = g::LocationPlus1::LOCAL, .dimension = 2,
                                                .format = g::TextureFormat::DEPTH24_D8, .linear = true,
                                                .format_bit7 = true, .mipmap = 1}
                   .pack()),
              0x0001B021u);  // CELL_GCM_TEXTURE_DEPTH24_D8 | LN = 0xB0 in bits 15:8
    EXPECT_EQ((args::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = g::BlendFactor::SRC_ALPHA, .alpha = g::BlendFactor::ONE}
                   .pack()),
              0x00010302u);
}

TEST(Fields, UnpackInverts) {
    const auto f = args::NV4097_SET_SURFACE_FORMAT::unpack(0x0A0B3148u);
    EXPECT_EQ(f.antialias, g::SurfaceAntialias::DIAGONAL_CENTERED_2);
    EXPECT_EQ(f.log2width, 11u);
    EXPECT_EQ(args::NV4097_DRAW_INDEX_ARRAY::unpack(0xFF000010u).count, 256u);
    EXPECT_FLOAT_EQ(args::NV4097_SET_DEPTH_BOUNDS_MAX::unpack(0x3F800000u).value, 1.0f);
}
