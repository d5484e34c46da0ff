#include "cmdbuf/gcm.h"

#include <algorithm>
#include <bit>

#include "cmdbuf/args.h"

namespace cmdbuf::gcm {

namespace a = args;

bool setSurface(CommandWriter& w, const SurfaceDesc& s) {
    return w.put(a::NV4097_SET_SURFACE_FORMAT{.color = s.colorFormat, .depth = s.depthFormat, .type = s.type, .antialias = s.antialias}) &&
           w.put(a::NV4097_SET_SURFACE_COLOR_TARGET{.target = s.target}) &&
           w.put(a::NV4097_SET_SURFACE_COLOR_AOFFSET{.offset = s.colorOffset[0]}) && w.put(a::NV4097_SET_SURFACE_PITCH_A{.pitch = s.colorPitch[0]}) &&
           w.put(a::NV4097_SET_SURFACE_COLOR_BOFFSET{.offset = s.colorOffset[1]}) && w.put(a::NV4097_SET_SURFACE_PITCH_B{.pitch = s.colorPitch[1]}) &&
           w.put(a::NV4097_SET_SURFACE_COLOR_COFFSET{.offset = s.colorOffset[2]}) && w.put(a::NV4097_SET_SURFACE_PITCH_C{.pitch = s.colorPitch[2]}) &&
           w.put(a::NV4097_SET_SURFACE_COLOR_DOFFSET{.offset = s.colorOffset[3]}) && w.put(a::NV4097_SET_SURFACE_PITCH_D{.pitch = s.colorPitch[3]}) &&
           w.put(a::NV4097_SET_SURFACE_ZETA_OFFSET{.offset = s.zetaOffset}) && w.put(a::NV4097_SET_SURFACE_PITCH_Z{.pitch = s.zetaPitch}) &&
           w.put(a::NV4097_SET_SURFACE_CLIP_HORIZONTAL{.x = s.x, .width = s.width}) &&
           w.put(a::NV4097_SET_SURFACE_CLIP_VERTICAL{.y = s.y, .height = s.height});
}

bool setViewport(CommandWriter& w, float x, float y, float width, float height, float zMin, float zMax) {
    const float scale[4] = {width / 2.0f, -(height / 2.0f), (zMax - zMin) / 2.0f, 0.0f};
    const float offset[4] = {x + width / 2.0f, y + height / 2.0f, (zMax + zMin) / 2.0f, 0.0f};
    uint32_t sw[4], ow[4];
    for (int i = 0; i < 4; ++i) sw[i] = std::bit_cast<uint32_t>(scale[i]), ow[i] = std::bit_cast<uint32_t>(offset[i]);
    return w.putArray(Method::NV4097_SET_VIEWPORT_SCALE, 0, sw) && w.putArray(Method::NV4097_SET_VIEWPORT_OFFSET, 0, ow);
}

bool setScissor(CommandWriter& w, uint32_t x, uint32_t y, uint32_t width, uint32_t height) {
    return w.put(a::NV4097_SET_SCISSOR_HORIZONTAL{.x = x, .width = width}) &&
           w.put(a::NV4097_SET_SCISSOR_VERTICAL{.y = y, .height = height});
}

bool setRenderTarget(CommandWriter& w, const SurfaceDesc& s) {
    return setSurface(w, s) && setScissor(w, s.x, s.y, s.width, s.height) &&
           setViewport(w, static_cast<float>(s.x), static_cast<float>(s.y), static_cast<float>(s.width), static_cast<float>(s.height));
}

bool setTransformConstants(CommandWriter& w, uint32_t slot, std::span<const uint32_t> values) {
    for (size_t at = 0; at < values.size(); at += kConstantsPerLoad) {
        const size_t n = std::min(kConstantsPerLoad, values.size() - at);
        if (!w.put(a::NV4097_SET_TRANSFORM_CONSTANT_LOAD{.slot = slot + static_cast<uint32_t>(at / 4)}) ||
            !w.putArray(Method::NV4097_SET_TRANSFORM_CONSTANT, 0, values.subspan(at, n)))
            return false;
    }
    return true;
}

bool setTransformConstants(CommandWriter& w, uint32_t slot, std::span<const float> values) {
    uint32_t words[kConstantsPerLoad];
    for (size_t at = 0; at < values.size(); at += kConstantsPerLoad) {
        const size_t n = std::min(kConstantsPerLoad, values.size() - at);
        for (size_t i = 0; i < n; ++i) words[i] = std::bit_cast<uint32_t>(values[at + i]);
        if (!setTransformConstants(w, slot + static_cast<uint32_t>(at / 4), std::span<const uint32_t>(words, n))) return false;
    }
    return true;
}

bool bindTexture2D(CommandWriter& w, uint32_t unit, const TextureDesc& t) {
    return w.put(a::NV4097_SET_TEXTURE_OFFSET{.offset = t.offset}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_FORMAT{.location = t.location, .dimension = 2, .format = t.format, .linear = true,
                                              .format_bit7 = true, .mipmap = t.levels}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_ADDRESS{.wrap_s = t.wrap, .wrap_t = t.wrap, .wrap_r = t.wrap, .zfunc = t.zfunc}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_CONTROL0{.max_lod = t.maxLod, .enable = true}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_FILTER{.conv = t.convolution, .min = t.minFilter, .mag = t.magFilter}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_IMAGE_RECT{.height = t.height, .width = t.width}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_CONTROL3{.pitch = t.pitch ? t.pitch : t.width * 4, .depth = 1}, unit);
}

bool setStencilFace(CommandWriter& w, const StencilFace& f, bool back) {
    if (back)
        return w.put(a::NV4097_SET_BACK_STENCIL_FUNC{.func = f.func}) && w.put(a::NV4097_SET_BACK_STENCIL_FUNC_REF{.ref = f.ref}) &&
               w.put(a::NV4097_SET_BACK_STENCIL_FUNC_MASK{.mask = f.funcMask}) && w.put(a::NV4097_SET_BACK_STENCIL_MASK{.mask = f.writeMask}) &&
               w.put(a::NV4097_SET_BACK_STENCIL_OP_FAIL{.op = f.fail}) && w.put(a::NV4097_SET_BACK_STENCIL_OP_ZFAIL{.op = f.zfail}) &&
               w.put(a::NV4097_SET_BACK_STENCIL_OP_ZPASS{.op = f.zpass});
    return w.put(a::NV4097_SET_STENCIL_FUNC{.func = f.func}) && w.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = f.ref}) &&
           w.put(a::NV4097_SET_STENCIL_FUNC_MASK{.mask = f.funcMask}) && w.put(a::NV4097_SET_STENCIL_MASK{.mask = f.writeMask}) &&
           w.put(a::NV4097_SET_STENCIL_OP_FAIL{.op = f.fail}) && w.put(a::NV4097_SET_STENCIL_OP_ZFAIL{.op = f.zfail}) &&
           w.put(a::NV4097_SET_STENCIL_OP_ZPASS{.op = f.zpass});
}

bool setBlend(CommandWriter& w, const BlendDesc& b) {
    return w.put(a::NV4097_SET_BLEND_ENABLE{.enable = b.enable}) &&
           w.put(a::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = b.srcRgb, .alpha = b.srcAlpha}) &&
           w.put(a::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = b.dstRgb, .alpha = b.dstAlpha}) &&
           w.put(a::NV4097_SET_BLEND_EQUATION{.rgb = b.equationRgb, .alpha = b.equationAlpha});
}

namespace {

// The draw words of `count` vertices from `first` (DRAW_ARRAYS or DRAW_INDEX_ARRAY: the same
// fields), each packet at most what is left of the writer's span (so a chaining writer goes on
// in its next chunk) and at most 2047 words.
template <typename Draw>
bool drawWordsOf(CommandWriter& w, uint32_t first, uint32_t count) {
    const uint32_t batches = (count + kVerticesPerDrawWord - 1) / kVerticesPerDrawWord;
    if (batches == 1) return w.put(Draw{.first = first, .count = count});
    uint32_t words[kMaxPacketCount];
    for (uint32_t done = 0; done < batches;) {
        const size_t room = w.remaining() > 1 ? w.remaining() - 1 : 1;
        const uint32_t n = static_cast<uint32_t>(std::min<size_t>({batches - done, kMaxPacketCount, room}));
        for (uint32_t i = 0; i < n; ++i, ++done) {
            const uint32_t at = done * kVerticesPerDrawWord;
            words[i] = Draw{.first = first + at, .count = std::min(kVerticesPerDrawWord, count - at)}.pack();
        }
        if (!w.putNonIncreasing(Draw::kMethod, 0, std::span<const uint32_t>(words, n))) return false;
    }
    return true;
}

}  // namespace

bool drawArrays(CommandWriter& w, uint32_t primitive, uint32_t first, uint32_t count) {
    return w.put(a::NV4097_SET_BEGIN_END{.primitive = primitive}) && drawWordsOf<a::NV4097_DRAW_ARRAYS>(w, first, count) &&
           w.put(a::NV4097_SET_BEGIN_END{.primitive = Primitive::END});
}

bool drawIndexed(CommandWriter& w, uint32_t primitive, uint32_t first, uint32_t count) {
    return w.put(a::NV4097_SET_BEGIN_END{.primitive = primitive}) && drawWordsOf<a::NV4097_DRAW_INDEX_ARRAY>(w, first, count) &&
           w.put(a::NV4097_SET_BEGIN_END{.primitive = Primitive::END});
}

bool writeBackEndLabel(CommandWriter& w, uint32_t offset, uint32_t value) {
    static_assert(a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE::kOffset == a::NV4097_SET_SEMAPHORE_OFFSET::kOffset + 4);
    const uint32_t words[2] = {a::NV4097_SET_SEMAPHORE_OFFSET{.offset = offset}.pack(),
                               a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = value}.pack()};
    return w.putPacket(Method::NV4097_SET_SEMAPHORE_OFFSET, words);
}

}  // namespace cmdbuf::gcm
