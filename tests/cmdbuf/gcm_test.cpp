// The GCM helpers: each writes exactly the words its constexpr count says, and the words decode
// back (the one decoder, decoder.h) to the registers and values the helper was asked to set.
#include <bit>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cmdbuf/decoder.h"
#include "cmdbuf/gcm.h"

using namespace cmdbuf;

namespace {

struct Call {
    Method method;
    uint32_t index;
    uint32_t value;
    bool operator==(const Call&) const = default;
};

std::string describe(const std::vector<Call>& calls) {
    std::string s;
    for (const Call& c : calls) s += registerName(c.method, c.index) + " = " + formatFields(c.method, c.value) + "\n";
    return s;
}

// Decodes `words` whole; every packet must be complete and every register known.
std::vector<Call> decodeAll(std::span<const uint32_t> words) {
    struct V : DecoderVisitor {
        std::vector<Call> calls;
        bool bad = false;
        bool onMethod(size_t, const MethodCall& c) {
            calls.push_back({c.method, c.index, c.value});
            return true;
        }
        bool onUnknownMethod(size_t, uint32_t, uint32_t) { return bad = true, false; }
        void onInvalid(size_t, uint32_t) { bad = true; }
    } v;
    for (size_t at = 0; at < words.size();) {
        const size_t n = decodePacket(words.subspan(at), v, at);
        EXPECT_NE(n, 0u) << "a partial packet at word " << at;
        if (n == 0) break;
        at += n;
    }
    EXPECT_FALSE(v.bad);
    return v.calls;
}

uint32_t f(float x) { return std::bit_cast<uint32_t>(x); }

// Runs `write` on a writer with room to spare and checks its size against `expectedWords`.
template <typename Write>
std::vector<Call> written(size_t expectedWords, const Write& write) {
    std::vector<uint32_t> buf(expectedWords + 64, 0xDEADBEEF);
    CommandWriter w(buf);
    EXPECT_TRUE(write(w));
    EXPECT_EQ(w.size(), expectedWords) << "the constexpr word count is not what the helper wrote";
    EXPECT_EQ(buf[w.size()], 0xDEADBEEFu) << "wrote past its count";
    // With exactly the counted words it fits; with one word fewer it writes nothing more than it can.
    std::vector<uint32_t> exact(expectedWords);
    CommandWriter we(exact);
    EXPECT_TRUE(write(we)) << "does not fit in its own word count";
    if (expectedWords > 0) {
        std::vector<uint32_t> shortBuf(expectedWords - 1);
        CommandWriter ws(shortBuf);
        EXPECT_FALSE(write(ws)) << "fits in fewer words than its count";
    }
    return decodeAll(w.written());
}

TEST(Gcm, SetSurfaceWritesEveryRegisterOfTheSurface) {
    const gcm::SurfaceDesc s{.antialias = gcm::antialiasFor(2), .target = gcm::SurfaceTarget::TARGET_MRT3,
                             .colorOffset = {0x1000, 0x2000, 0x3000, 0x4000}, .colorPitch = {2560, 2560, 2560, 2560},
                             .zetaOffset = 0x5000, .zetaPitch = 2560, .x = 0, .y = 0, .width = 320, .height = 180};
    const auto calls = written(gcm::kSetSurfaceWords, [&](CommandWriter& w) { return gcm::setSurface(w, s); });
    const std::vector<Call> expect = {
        {Method::NV4097_SET_SURFACE_FORMAT, 0, args::NV4097_SET_SURFACE_FORMAT{.color = gcm::SurfaceColorFormat::A8R8G8B8,
                                                                               .depth = gcm::SurfaceDepthFormat::Z24S8,
                                                                               .type = gcm::SurfaceType::PITCH,
                                                                               .antialias = gcm::SurfaceAntialias::DIAGONAL_CENTERED_2}.pack()},
        {Method::NV4097_SET_SURFACE_COLOR_TARGET, 0, gcm::SurfaceTarget::TARGET_MRT3},
        {Method::NV4097_SET_SURFACE_COLOR_AOFFSET, 0, 0x1000}, {Method::NV4097_SET_SURFACE_PITCH_A, 0, 2560},
        {Method::NV4097_SET_SURFACE_COLOR_BOFFSET, 0, 0x2000}, {Method::NV4097_SET_SURFACE_PITCH_B, 0, 2560},
        {Method::NV4097_SET_SURFACE_COLOR_COFFSET, 0, 0x3000}, {Method::NV4097_SET_SURFACE_PITCH_C, 0, 2560},
        {Method::NV4097_SET_SURFACE_COLOR_DOFFSET, 0, 0x4000}, {Method::NV4097_SET_SURFACE_PITCH_D, 0, 2560},
        {Method::NV4097_SET_SURFACE_ZETA_OFFSET, 0, 0x5000}, {Method::NV4097_SET_SURFACE_PITCH_Z, 0, 2560},
        {Method::NV4097_SET_SURFACE_CLIP_HORIZONTAL, 0, 320u << 16},
        {Method::NV4097_SET_SURFACE_CLIP_VERTICAL, 0, 180u << 16},
    };
    EXPECT_EQ(calls, expect) << describe(calls);
}

TEST(Gcm, ViewportScissorAndRenderTarget) {
    auto vp = written(gcm::kSetViewportWords, [](CommandWriter& w) { return gcm::setViewport(w, 10, 20, 640, 360, 0.25f, 0.75f); });
    const std::vector<Call> expectVp = {
        {Method::NV4097_SET_VIEWPORT_SCALE, 0, f(320)}, {Method::NV4097_SET_VIEWPORT_SCALE, 1, f(-180)},
        {Method::NV4097_SET_VIEWPORT_SCALE, 2, f(0.25f)}, {Method::NV4097_SET_VIEWPORT_SCALE, 3, f(0)},
        {Method::NV4097_SET_VIEWPORT_OFFSET, 0, f(330)}, {Method::NV4097_SET_VIEWPORT_OFFSET, 1, f(200)},
        {Method::NV4097_SET_VIEWPORT_OFFSET, 2, f(0.5f)}, {Method::NV4097_SET_VIEWPORT_OFFSET, 3, f(0)},
    };
    EXPECT_EQ(vp, expectVp) << describe(vp);
    auto sc = written(gcm::kSetScissorWords, [](CommandWriter& w) { return gcm::setScissor(w, 1, 2, 30, 40); });
    EXPECT_EQ(sc, (std::vector<Call>{{Method::NV4097_SET_SCISSOR_HORIZONTAL, 0, 1u | (30u << 16)},
                                     {Method::NV4097_SET_SCISSOR_VERTICAL, 0, 2u | (40u << 16)}}))
        << describe(sc);
    // The render target: the surface, then scissor and viewport of its clip.
    const gcm::SurfaceDesc s{.target = gcm::SurfaceTarget::NONE, .zetaOffset = 0x8000, .zetaPitch = 4096, .width = 1024, .height = 512};
    auto rt = written(gcm::kSetRenderTargetWords, [&](CommandWriter& w) { return gcm::setRenderTarget(w, s); });
    ASSERT_EQ(rt.size(), 14u + 2u + 8u);
    EXPECT_EQ(rt[1], (Call{Method::NV4097_SET_SURFACE_COLOR_TARGET, 0, gcm::SurfaceTarget::NONE}));
    EXPECT_EQ(rt[14], (Call{Method::NV4097_SET_SCISSOR_HORIZONTAL, 0, 1024u << 16}));
    EXPECT_EQ(rt[15], (Call{Method::NV4097_SET_SCISSOR_VERTICAL, 0, 512u << 16}));
    EXPECT_EQ(rt[16], (Call{Method::NV4097_SET_VIEWPORT_SCALE, 0, f(512)}));
    EXPECT_EQ(rt[17], (Call{Method::NV4097_SET_VIEWPORT_SCALE, 1, f(-256)}));
    EXPECT_EQ(rt[20], (Call{Method::NV4097_SET_VIEWPORT_OFFSET, 0, f(512)}));
}

TEST(Gcm, TransformConstantsLoadEveryEightVec4) {
    for (size_t n : {size_t{0}, size_t{3}, size_t{16}, size_t{32}, size_t{33}, size_t{96}, size_t{100}}) {
        std::vector<float> v(n);
        for (size_t i = 0; i < n; ++i) v[i] = static_cast<float>(i) * 0.5f;
        auto calls = written(gcm::transformConstantWords(n),
                             [&](CommandWriter& w) { return gcm::setTransformConstants(w, 7, std::span<const float>(v)); });
        std::vector<Call> expect;
        for (size_t at = 0; at < n; at += 32) {
            expect.push_back({Method::NV4097_SET_TRANSFORM_CONSTANT_LOAD, 0, static_cast<uint32_t>(7 + at / 4)});
            for (size_t i = at; i < std::min(n, at + 32); ++i)
                expect.push_back({Method::NV4097_SET_TRANSFORM_CONSTANT, static_cast<uint32_t>(i - at), f(v[i])});
        }
        EXPECT_EQ(calls, expect) << n << " constants\n" << describe(calls);
    }
    EXPECT_EQ(gcm::transformConstantWords(16), 2u + 1u + 16u);
    EXPECT_EQ(gcm::transformConstantWords(33), 2 * 3u + 33u);
}

TEST(Gcm, BindTexture2DSetsTheWholeUnit) {
    const gcm::TextureDesc t{.offset = 0x10000, .format = gcm::TextureFormat::DEPTH24_D8, .width = 512, .height = 256, .levels = 3,
                             .wrap = gcm::TextureWrap::WRAP, .zfunc = gcm::TextureZfunc::LEQUAL,
                             .minFilter = gcm::TextureMinFilter::LINEAR_NEAREST, .magFilter = gcm::TextureMagFilter::LINEAR};
    auto calls = written(gcm::kBindTexture2DWords, [&](CommandWriter& w) { return gcm::bindTexture2D(w, 5, t); });
    ASSERT_EQ(calls.size(), 7u) << describe(calls);
    for (const Call& c : calls) EXPECT_EQ(c.index, 5u) << registerName(c.method, c.index);
    EXPECT_EQ(calls[0], (Call{Method::NV4097_SET_TEXTURE_OFFSET, 5, 0x10000}));
    const auto fmt = args::NV4097_SET_TEXTURE_FORMAT::unpack(calls[1].value);
    EXPECT_EQ(fmt.format, gcm::TextureFormat::DEPTH24_D8);
    EXPECT_EQ(fmt.mipmap, 3u);
    EXPECT_EQ(fmt.dimension, 2u);
    EXPECT_EQ(fmt.location, gcm::LocationPlus1::LOCAL);
    const auto addr = args::NV4097_SET_TEXTURE_ADDRESS::unpack(calls[2].value);
    EXPECT_EQ(addr.wrap_s, gcm::TextureWrap::WRAP);
    EXPECT_EQ(addr.wrap_r, gcm::TextureWrap::WRAP);
    EXPECT_EQ(addr.zfunc, gcm::TextureZfunc::LEQUAL);
    EXPECT_TRUE(args::NV4097_SET_TEXTURE_CONTROL0::unpack(calls[3].value).enable);
    const auto filter = args::NV4097_SET_TEXTURE_FILTER::unpack(calls[4].value);
    EXPECT_EQ(filter.min, gcm::TextureMinFilter::LINEAR_NEAREST);
    EXPECT_EQ(filter.mag, gcm::TextureMagFilter::LINEAR);
    EXPECT_EQ(calls[5], (Call{Method::NV4097_SET_TEXTURE_IMAGE_RECT, 5, (512u << 16) | 256u}));
    EXPECT_EQ(calls[6].method, Method::NV4097_SET_TEXTURE_CONTROL3);
    EXPECT_EQ(args::NV4097_SET_TEXTURE_CONTROL3::unpack(calls[6].value).pitch, 2048u);  // width × 4
}

TEST(Gcm, StencilFaceFrontAndBack) {
    const gcm::StencilFace s{.func = gcm::CompareFunc::EQUAL, .ref = 3, .funcMask = 1, .writeMask = 2,
                             .fail = gcm::StencilOp::ZERO, .zfail = gcm::StencilOp::KEEP, .zpass = gcm::StencilOp::REPLACE};
    auto front = written(gcm::kSetStencilFaceWords, [&](CommandWriter& w) { return gcm::setStencilFace(w, s); });
    const std::vector<Call> expectFront = {
        {Method::NV4097_SET_STENCIL_FUNC, 0, gcm::CompareFunc::EQUAL}, {Method::NV4097_SET_STENCIL_FUNC_REF, 0, 3},
        {Method::NV4097_SET_STENCIL_FUNC_MASK, 0, 1}, {Method::NV4097_SET_STENCIL_MASK, 0, 2},
        {Method::NV4097_SET_STENCIL_OP_FAIL, 0, gcm::StencilOp::ZERO}, {Method::NV4097_SET_STENCIL_OP_ZFAIL, 0, gcm::StencilOp::KEEP},
        {Method::NV4097_SET_STENCIL_OP_ZPASS, 0, gcm::StencilOp::REPLACE},
    };
    EXPECT_EQ(front, expectFront) << describe(front);
    auto back = written(gcm::kSetStencilFaceWords, [&](CommandWriter& w) { return gcm::setStencilFace(w, s, true); });
    const std::vector<Call> expectBack = {
        {Method::NV4097_SET_BACK_STENCIL_FUNC, 0, gcm::CompareFunc::EQUAL}, {Method::NV4097_SET_BACK_STENCIL_FUNC_REF, 0, 3},
        {Method::NV4097_SET_BACK_STENCIL_FUNC_MASK, 0, 1}, {Method::NV4097_SET_BACK_STENCIL_MASK, 0, 2},
        {Method::NV4097_SET_BACK_STENCIL_OP_FAIL, 0, gcm::StencilOp::ZERO},
        {Method::NV4097_SET_BACK_STENCIL_OP_ZFAIL, 0, gcm::StencilOp::KEEP},
        {Method::NV4097_SET_BACK_STENCIL_OP_ZPASS, 0, gcm::StencilOp::REPLACE},
    };
    EXPECT_EQ(back, expectBack) << describe(back);
}

TEST(Gcm, Blend) {
    auto calls = written(gcm::kSetBlendWords, [](CommandWriter& w) {
        return gcm::setBlend(w, {.enable = true, .srcRgb = gcm::BlendFactor::SRC_ALPHA, .srcAlpha = gcm::BlendFactor::ONE,
                                 .dstRgb = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA, .dstAlpha = gcm::BlendFactor::ZERO,
                                 .equationAlpha = gcm::BlendEquation::MAX});
    });
    const std::vector<Call> expect = {
        {Method::NV4097_SET_BLEND_ENABLE, 0, 1},
        {Method::NV4097_SET_BLEND_FUNC_SFACTOR, 0, (gcm::BlendFactor::ONE << 16) | gcm::BlendFactor::SRC_ALPHA},
        {Method::NV4097_SET_BLEND_FUNC_DFACTOR, 0, (gcm::BlendFactor::ZERO << 16) | gcm::BlendFactor::ONE_MINUS_SRC_ALPHA},
        {Method::NV4097_SET_BLEND_EQUATION, 0, (gcm::BlendEquation::MAX << 16) | gcm::BlendEquation::FUNC_ADD},
    };
    EXPECT_EQ(calls, expect) << describe(calls);
}

// BEGIN, the draw words (256 each, the last one the remainder), END.
std::vector<Call> expectedDraw(Method draw, uint32_t primitive, uint32_t first, uint32_t count) {
    std::vector<Call> e = {{Method::NV4097_SET_BEGIN_END, 0, primitive}};
    for (uint32_t at = 0; at < count; at += 256)
        e.push_back({draw, 0, ((std::min(256u, count - at) - 1) << 24) | (first + at)});
    e.push_back({Method::NV4097_SET_BEGIN_END, 0, gcm::Primitive::END});
    return e;
}

TEST(Gcm, DrawsBatch256PerWordAndSplitPacketsAt2047) {
    for (uint32_t count : {3u, 256u, 257u, 1000u, 2047u * 256u, 2047u * 256u + 1u, 5000u * 256u + 7u}) {
        auto arrays = written(gcm::drawWords(count), [&](CommandWriter& w) { return gcm::drawArrays(w, gcm::Primitive::TRIANGLES, 12, count); });
        EXPECT_EQ(arrays, expectedDraw(Method::NV4097_DRAW_ARRAYS, gcm::Primitive::TRIANGLES, 12, count)) << count;
        auto indexed = written(gcm::drawWords(count), [&](CommandWriter& w) { return gcm::drawIndexed(w, gcm::Primitive::TRIANGLE_STRIP, 0, count); });
        EXPECT_EQ(indexed, expectedDraw(Method::NV4097_DRAW_INDEX_ARRAY, gcm::Primitive::TRIANGLE_STRIP, 0, count)) << count;
    }
    EXPECT_EQ(gcm::drawWords(3), 6u);  // BEGIN, one DRAW word, END: three registers
    EXPECT_EQ(gcm::drawWords(0), 4u);
    // drawBatchesIn is the inverse: the most batches whose packets fit the words.
    for (size_t words : {size_t{1}, size_t{2}, size_t{100}, size_t{2048}, size_t{2049}, size_t{4096}, size_t{4097}}) {
        const uint32_t b = gcm::drawBatchesIn(words);
        EXPECT_LE(CommandWriter::wordsForData(b), words) << words;
        EXPECT_GT(CommandWriter::wordsForData(b + 1), words) << words;
    }
}

TEST(Gcm, BackEndLabelIsOnePacket) {
    std::vector<uint32_t> buf(3);
    CommandWriter w(buf);
    ASSERT_TRUE(gcm::writeBackEndLabel(w, 0x40, 0x1234));
    EXPECT_EQ(w.size(), gcm::kBackEndLabelWords);
    EXPECT_EQ(headerCount(buf[0]), 2u) << "the offset and the release must be one packet, never split by a chain";
    EXPECT_EQ(decodeAll(buf), (std::vector<Call>{{Method::NV4097_SET_SEMAPHORE_OFFSET, 0, 0x40},
                                                 {Method::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE, 0, 0x1234}}));
}

// The overflow handler continues a command in new memory, whole: the libgcm reserve callback.
TEST(Gcm, AnOverflowHandlerMovesTheWholePacketToNewMemory) {
    std::vector<uint32_t> first(10, 0xDEADBEEF), second(64, 0xDEADBEEF);
    struct Handler final : OverflowHandler {
        std::vector<uint32_t>* next;
        size_t asked = 0, calls = 0;
        bool makeRoom(CommandWriter& w, size_t words) override {
            ++calls;
            asked = words;
            w.rebind(*next, 0x1000);
            return true;
        }
    } h;
    h.next = &second;
    CommandWriter w(first);
    w.setOverflowHandler(&h);
    ASSERT_TRUE(gcm::setScissor(w, 0, 0, 8, 8));  // 4 words
    ASSERT_TRUE(w.put(args::NV4097_SET_DEPTH_MASK{.enable = true}));  // 6
    const float c[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    ASSERT_TRUE(gcm::setTransformConstants(w, 0, std::span<const float>(c)));  // LOAD fits (8), the 9-word packet does not
    EXPECT_EQ(h.calls, 1u);
    EXPECT_EQ(h.asked, 9u);
    EXPECT_EQ(first[8], 0xDEADBEEFu) << "part of the packet stayed behind";
    EXPECT_EQ(w.baseOffset(), 0x1000u);
    EXPECT_EQ(w.size(), 9u);
    EXPECT_EQ(headerCount(second[0]), 8u);
    EXPECT_FALSE(w.overflowed());
}

}  // namespace
