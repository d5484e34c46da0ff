// The resolve pass: RT0's samples into the HDR surface (RGBA16F, one sample per pixel, linear
// radiance), where the post chain starts. 2× MSAA through the texture unit's quincunx convolution
// (Killzone 2's resolve: the pixel's two samples and three of its neighbours'), otherwise the box
// filter: every sample of the pixel fetched (nearest) and averaged.
#include "passes/commands.h"

#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;

Status writeResolve(alloc::SubListWriter& w, const PassContext& ctx, uint32_t target) {
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    const Layout& L = res.layout;
    const uint32_t W = opt.width, H = opt.height;
    const bool quincunx = opt.quincunx && opt.msaa == 2;
    const uint32_t desc[10] = {kFpResolve, 2,
                               f2u(static_cast<float>(L.sx)), f2u(static_cast<float>(L.sy)),
                               f2u(1.0f / static_cast<float>(W * L.sx)), f2u(1.0f / static_cast<float>(H * L.sy)),
                               f2u(quincunx ? 1.0f : 0.0f), 0, 0, 0};
    gcm::TextureDesc source = textureDesc(GpuTexture{L.rt[0], W * L.sx, H * L.sy, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE);
    if (quincunx) {
        source.convolution = gcm::TextureConvolution::QUINCUNX;
        source.minFilter = gcm::TextureMinFilter::CONVOLUTION_MIN;
        source.magFilter = gcm::TextureMagFilter::CONVOLUTION_MAG;
    }
    constexpr uint32_t kStateWords = 8 * gcm::kPutWords;
    const uint32_t consumer =
        static_cast<uint32_t>(gcm::kSetRenderTargetWords + kStateWords + gcm::kBindTexture2DWords + kFullScreenTriangleWords);
    return w.embed(desc, consumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        return gcm::setRenderTarget(c, {.colorFormat = gcm::SurfaceColorFormat::F_W16Z16Y16X16, .target = gcm::SurfaceTarget::TARGET_0,
                                        .colorOffset = {target}, .colorPitch = {W * 8}, .zetaOffset = L.zeta, .zetaPitch = W * 4,
                                        .width = W, .height = H}) &&
               c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
               c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) && c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) &&
               c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
               c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
               c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
               gcm::bindTexture2D(c, 0, source) && fullScreenTriangle(c, res.fullScreenVb);
    });
}

}  // namespace cf::render
