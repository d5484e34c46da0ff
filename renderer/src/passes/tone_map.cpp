// The tone map (docs/RENDERER.md "Post chain: exposure, tone map, grading, vignette"): the seed's
// photographic operator — exposure from the adapted log-average luminance (key / L̄, read by the
// program as a texture: no read-back) or a fixed exposure, Reinhard's extended curve with a white
// point — and sRGB into an 8-bit target.
#include "passes/post_draw.h"

#include "programs.h"

namespace cf::render {

Status writeToneMap(alloc::SubListWriter& w, const PassContext& ctx, uint32_t hdr, uint32_t adapted, uint32_t ldr) {
    const RenderOptions& opt = ctx.opt;
    const uint32_t W = opt.width, H = opt.height;
    const bool autoExposure = adapted != kNoSurface;
    const uint32_t desc[10] = {kFpToneMap, 2, f2u(autoExposure ? 1.0f : 0.0f), f2u(opt.exposureKey), f2u(opt.exposure),
                               f2u(1.0f / (opt.whitePoint * opt.whitePoint)), f2u(kLumR), f2u(kLumG), f2u(kLumB), 0};
    const gcm::TextureDesc units[2] = {postTexture(hdr, W, H, true), postTexture(autoExposure ? adapted : hdr, 1, 1, true)};
    return writePostDraw(w, ctx, desc, PostTarget{ldr, W, H, false}, std::span(units, autoExposure ? 2 : 1));
}

}  // namespace cf::render
