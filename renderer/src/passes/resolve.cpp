// The resolve pass: RT0's samples averaged by the NV3089 scaled blit (frame.exr).
#include "passes/commands.h"

namespace cf::render {

namespace a = cmdbuf::args;
using cmdbuf::Method;

Status writeResolve(alloc::SubListWriter& w, const PassContext& ctx) {
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    const Layout& L = res.layout;
    const uint32_t W = opt.width, H = opt.height;
    // Resolve RT0: the NV3089 scaled blit averages the samples of each pixel (box filter).
    cmdbuf::CommandWriter& c = w.writer();
    const bool ok = c.put(a::NV3089_SET_CONTEXT_DMA_IMAGE{.handle = gcm::ContextDma::MEMORY_FRAME_BUFFER}) &&
          c.put(a::NV3089_SET_CONTEXT_SURFACE{.handle = gcm::ContextSurface::SURFACE2D}) &&
          c.put(a::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN{.handle = gcm::ContextDma::MEMORY_FRAME_BUFFER}) &&
          c.put(a::NV3062_SET_COLOR_FORMAT{.format = gcm::Surface2dFormat::A8R8G8B8}) &&
          c.put(a::NV3062_SET_PITCH{.source = L.colorPitch, .destin = W * 4}) &&
          c.put(a::NV3062_SET_OFFSET_DESTIN{.offset = L.resolved}) &&
          c.put(a::NV3089_SET_COLOR_FORMAT{.format = gcm::TransferScaleFormat::A8R8G8B8}) &&
          c.put(a::NV3089_SET_OPERATION{.operation = gcm::TransferOperation::SRCCOPY}) &&
          c.put(a::NV3089_CLIP_POINT{.x = 0, .y = 0}) && c.put(a::NV3089_CLIP_SIZE{.width = W, .height = H}) &&
          c.put(a::NV3089_IMAGE_OUT_POINT{.x = 0, .y = 0}) && c.put(a::NV3089_IMAGE_OUT_SIZE{.width = W, .height = H}) &&
          c.put(a::NV3089_DS_DX{.ratio = L.sx << 20}) && c.put(a::NV3089_DT_DY{.ratio = L.sy << 20}) &&
          c.put(a::NV3089_IMAGE_IN_SIZE{.width = W * L.sx, .height = H * L.sy}) &&
          c.put(a::NV3089_IMAGE_IN_FORMAT{.pitch = L.colorPitch, .origin = gcm::TransferOrigin::CORNER,
                                          .interpolator = gcm::TransferInterpolator::FOH}) &&
          c.put(a::NV3089_IMAGE_IN_OFFSET{.offset = L.rt[0]}) && c.put(a::NV3089_IMAGE_IN{.x = 0, .y = 0});
    return w.result(ok);
}

}  // namespace cf::render
