// The setup pass: the G-buffer's surfaces, its clears and the state the frame starts from.
#include "passes/commands.h"

namespace cf::render {

namespace a = cmdbuf::args;
using cmdbuf::Method;

Status writeSetup(alloc::SubListWriter& w, const PassContext& ctx) {
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    cmdbuf::CommandWriter& c = w.writer();
    // Clear colour, depth (far) and stencil of the whole G-buffer.
    const bool ok = surfaceGBuffer(c, opt, res.layout) &&
          c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
          c.put(a::NV4097_SET_COLOR_MASK_MRT{.mrt1_a = true, .mrt1_r = true, .mrt1_g = true, .mrt1_b = true,
                                             .mrt2_a = true, .mrt2_r = true, .mrt2_g = true, .mrt2_b = true,
                                             .mrt3_a = true, .mrt3_r = true, .mrt3_g = true, .mrt3_b = true}) &&
          c.put(a::NV4097_SET_COLOR_CLEAR_VALUE::unpack(0)) &&
          c.put(a::NV4097_SET_ZSTENCIL_CLEAR_VALUE{.stencil = 0, .depth = 0xFFFFFF}) &&
          c.put(a::NV4097_SET_STENCIL_MASK{.mask = 0xFF}) && c.putRaw(Method::NV4097_CLEAR_SURFACE, 0, 0xF3) &&
          c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
          c.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = true}) &&
          c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0}) &&
          c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) &&
          c.put(a::NV4097_SET_CULL_FACE{.face = gcm::CullFace::BACK}) &&
          c.put(a::NV4097_SET_FRONT_FACE{.face = gcm::FrontFace::CCW});
    return w.result(ok);
}

}  // namespace cf::render
