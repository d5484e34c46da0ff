// The LDR post passes (docs/RENDERER.md "Post chain: exposure, tone map, grading, vignette"):
// colour grading through the 3D LUT (uploaded once with the frame's resources; a 2D strip, since
// the RSX's texture unit as emulated reads 2D textures only, interpolated between slices by the
// program) and the vignette. Each reads the current LDR image and writes the next.
#include "passes/post_draw.h"

#include "programs.h"

namespace cf::render {

Status writeGrade(alloc::SubListWriter& w, const PassContext& ctx, uint32_t in, uint32_t out) {
    const uint32_t W = ctx.opt.width, H = ctx.opt.height;
    const GpuLut& lut = ctx.res.lut;
    const float n = static_cast<float>(lut.size);
    const uint32_t desc[14] = {kFpGrade, 3, f2u(n), f2u(1.0f / (n * n)), f2u(1.0f / n), 0,
                               f2u(lut.domainMin[0]), f2u(lut.domainMin[1]), f2u(lut.domainMin[2]), 0,
                               f2u(lut.invRange[0]), f2u(lut.invRange[1]), f2u(lut.invRange[2]), 0};
    const gcm::TextureDesc units[2] = {postTexture(in, W, H, false), postTexture(lut.offset, lut.size * lut.size, lut.size, true, true)};
    return writePostDraw(w, ctx, desc, PostTarget{out, W, H, false}, units);
}

Status writeVignette(alloc::SubListWriter& w, const PassContext& ctx, uint32_t in, uint32_t out) {
    const uint32_t W = ctx.opt.width, H = ctx.opt.height;
    const float cx = 0.5f * static_cast<float>(W), cy = 0.5f * static_cast<float>(H);
    const uint32_t desc[10] = {kFpVignette, 2, f2u(ctx.opt.vignetteStrength), f2u(cx), f2u(cy), f2u(1.0f / std::sqrt(cx * cx + cy * cy)),
                               f2u(kVignetteInner), 0, 0, 0};
    const gcm::TextureDesc units[1] = {postTexture(in, W, H, false)};
    return writePostDraw(w, ctx, desc, PostTarget{out, W, H, false}, units);
}

}  // namespace cf::render
