// The tone map (provisional post chain): exposure, filmic curve and sRGB into the LDR target.
#include "passes/commands.h"

#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;
using cmdbuf::Method;

Status writeToneMap(alloc::SubListWriter& w, const PassContext& ctx, uint32_t target) {
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    const Layout& L = res.layout;
    const uint32_t W = opt.width, H = opt.height;
    // Tone map into the LDR target: one sample per pixel, no depth.
    const uint32_t desc[6] = {kFpToneMap, 1, f2u(opt.exposure), 0, 0, 0};
    // The source: the HDR surface the resolve wrote (RGBA16F), one texel per pixel.
    const gcm::TextureDesc source = textureDesc(GpuTexture{L.hdr, W, H, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE,
                                                gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT);
    constexpr uint32_t kStateWords = 8 * gcm::kPutWords;
    const uint32_t consumer =
        static_cast<uint32_t>(gcm::kSetRenderTargetWords + kStateWords + gcm::kBindTexture2DWords + kFullScreenTriangleWords);
    return w.embed(desc, consumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        return gcm::setRenderTarget(c, {.target = gcm::SurfaceTarget::TARGET_0, .colorOffset = {target}, .colorPitch = {W * 4},
                                        .zetaOffset = L.zeta, .zetaPitch = W * 4, .width = W, .height = H}) &&
               c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
               c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) && c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) &&
               c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
               c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
               c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
               gcm::bindTexture2D(c, 0, source) && fullScreenTriangle(c, res.fullScreenVb);
    });
}

}  // namespace cf::render
