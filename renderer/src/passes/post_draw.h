// One full-screen draw of the post chain: a colour target of its own (A8R8G8B8 or RGBA16F, one
// sample per pixel, any size down to 1 × 1), no depth, stencil or culling, up to two textures, an
// optional blend, and the fragment program `desc` embedded in the chunk of the commands that read it.
#pragma once

#include <span>

#include "passes/commands.h"

namespace cf::render {

// A texture unit reading a post surface: pitch-linear, one level, clamped; nearest or bilinear.
inline gcm::TextureDesc postTexture(uint32_t offset, uint32_t width, uint32_t height, bool half, bool linear = false) {
    return textureDesc(GpuTexture{offset, width, height, 1}, linear, gcm::TextureWrap::CLAMP_TO_EDGE,
                       half ? gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT : gcm::TextureFormat::A8R8G8B8);
}

inline Status writePostDraw(alloc::SubListWriter& w, const PassContext& ctx, std::span<const uint32_t> desc, const PostTarget& t,
                            std::span<const gcm::TextureDesc> units, const gcm::BlendDesc& blend = {}) {
    namespace a = cmdbuf::args;
    const Layout& L = ctx.res.layout;
    constexpr uint32_t kStateWords = 7 * gcm::kPutWords;
    const uint32_t consumer = static_cast<uint32_t>(gcm::kSetRenderTargetWords + kStateWords + gcm::kSetBlendWords +
                                                    units.size() * gcm::kBindTexture2DWords + kFullScreenTriangleWords);
    return w.embed(desc, consumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        // The zeta surface is named (the RSX wants one) but neither tested nor written.
        bool ok = gcm::setRenderTarget(c, {.colorFormat = t.half ? gcm::SurfaceColorFormat::F_W16Z16Y16X16 : gcm::SurfaceColorFormat::A8R8G8B8,
                                           .target = gcm::SurfaceTarget::TARGET_0, .colorOffset = {t.offset},
                                           .colorPitch = {t.width * (t.half ? 8u : 4u)}, .zetaOffset = L.zeta, .zetaPitch = ctx.opt.width * 4,
                                           .width = t.width, .height = t.height}) &&
                  c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
                  c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) && gcm::setBlend(c, blend) &&
                  c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
                  c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
                  c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io});
        for (size_t i = 0; ok && i < units.size(); ++i) ok = gcm::bindTexture2D(c, static_cast<uint32_t>(i), units[i]);
        return ok && fullScreenTriangle(c, ctx.res.fullScreenVb);
    });
}

}  // namespace cf::render
