// The tone map (provisional post chain): exposure, filmic curve and sRGB into the LDR target.
#include "passes/commands.h"

#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;
namespace gcm = cmdbuf::gcm;
using cmdbuf::Method;

Status writeToneMap(alloc::SubListWriter& w, const PassContext& ctx) {
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    const Layout& L = res.layout;
    const uint32_t W = opt.width, H = opt.height;
    // Tone map into the LDR target: one sample per pixel, no depth.
    const uint32_t desc[6] = {kFpToneMap, 1, f2u(opt.exposure), 0, 0, 0};
    auto io = w.embedData(desc, 80 + kFullScreenTriangleWords + 8);
    if (!io) return io.error();
    if (Status s = w.ensure(80); !s) return s;
    cmdbuf::CommandWriter& c = w.writer();
    const float scale[4] = {W / 2.0f, -(H / 2.0f), 0.5f, 0.0f};
    const float offset[4] = {W / 2.0f, H / 2.0f, 0.5f, 0.0f};
    uint32_t sw[4], ow[4];
    for (int i = 0; i < 4; ++i) sw[i] = f2u(scale[i]), ow[i] = f2u(offset[i]);
    CHECK(c.put(a::NV4097_SET_SURFACE_FORMAT{.color = gcm::SurfaceColorFormat::A8R8G8B8, .depth = gcm::SurfaceDepthFormat::Z24S8,
                                             .type = gcm::SurfaceType::PITCH, .antialias = gcm::SurfaceAntialias::CENTER_1}) &&
          c.put(a::NV4097_SET_SURFACE_COLOR_TARGET{.target = gcm::SurfaceTarget::TARGET_0}) &&
          c.put(a::NV4097_SET_SURFACE_COLOR_AOFFSET{.offset = L.ldr}) && c.put(a::NV4097_SET_SURFACE_PITCH_A{.pitch = W * 4}) &&
          c.put(a::NV4097_SET_SURFACE_ZETA_OFFSET{.offset = L.zeta}) && c.put(a::NV4097_SET_SURFACE_PITCH_Z{.pitch = W * 4}) &&
          c.put(a::NV4097_SET_SURFACE_CLIP_HORIZONTAL{.x = 0, .width = W}) &&
          c.put(a::NV4097_SET_SURFACE_CLIP_VERTICAL{.y = 0, .height = H}) &&
          c.putArray(Method::NV4097_SET_VIEWPORT_SCALE, 0, sw) && c.putArray(Method::NV4097_SET_VIEWPORT_OFFSET, 0, ow) &&
          c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
          c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) && c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
          c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = *io}));
    if (opt.quincunx && opt.msaa == 2) {
        // Killzone 2's resolve: the tone map reads the 2× accumulation through the texture unit's
        // quincunx convolution (frame.exr keeps the box resolve, resolve.cpp).
        CHECK(bindTexture(c, 0, GpuTexture{L.rt[0], W * 2, H, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE) &&
              c.put(a::NV4097_SET_TEXTURE_FILTER{.conv = gcm::TextureConvolution::QUINCUNX, .min = gcm::TextureMinFilter::CONVOLUTION_MIN,
                                                 .mag = gcm::TextureMagFilter::CONVOLUTION_MAG}, 0));
    } else {
        CHECK(bindTexture(c, 0, GpuTexture{L.resolved, W, H, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE));
    }
    if (Status s = fullScreenTriangle(w, res.fullScreenVb); !s) return s;
    return {};
}

}  // namespace cf::render
