// The exposure pass (docs/RENDERER.md "Post chain: exposure, tone map, grading, vignette"): the
// log-average luminance of the HDR image, exp(mean log(δ + L)) (the seed's equation 5), reduced
// on the RSX — log(δ + L) averaged over 4 × 4 pixels, then 4 × 4 box reductions of RGBA16F
// surfaces down to 1 × 1 (edge texels weighted by the pixels they cover, so odd sizes are exact)
// — and blended by the ROP into the persistent 1 × 1 adapted luminance the tone map reads.
#include "passes/post_draw.h"

#include "programs.h"

namespace cf::render {

std::vector<std::pair<uint32_t, uint32_t>> luminanceChain(uint32_t width, uint32_t height) {
    std::vector<std::pair<uint32_t, uint32_t>> levels;
    uint32_t w = (width + 3) / 4, h = (height + 3) / 4;
    levels.emplace_back(w, h);
    while (w > 1 || h > 1) {
        w = (w + 3) / 4, h = (h + 3) / 4;
        levels.emplace_back(w, h);
    }
    return levels;
}

Status writeExposure(alloc::SubListWriter& w, const PassContext& ctx, const ExposureTargets& t, float adaptation, bool history) {
    const uint32_t W = ctx.opt.width, H = ctx.opt.height;
    const auto fw = [](uint32_t v) { return f2u(static_cast<float>(v)); };
    // log(δ + L) over 4 × 4 pixels.
    {
        const uint32_t desc[10] = {kFpLogLuminance, 2, f2u(1.0f / static_cast<float>(W)), f2u(1.0f / static_cast<float>(H)), fw(W), fw(H),
                                   f2u(kLumR), f2u(kLumG), f2u(kLumB), f2u(kLogLumDelta)};
        const gcm::TextureDesc units[1] = {postTexture(t.hdr, W, H, true)};
        if (Status s = writePostDraw(w, ctx, desc, t.chain[0], units); !s) return s;
    }
    // The reductions: level k's texels cover 4^(k+1) pixels across and down.
    uint32_t span = 4;
    for (size_t k = 1; k < t.chain.size(); ++k, span *= 4) {
        const PostTarget& src = t.chain[k - 1];
        const uint32_t desc[10] = {kFpLuminanceReduce, 2, f2u(1.0f / static_cast<float>(src.width)), f2u(1.0f / static_cast<float>(src.height)),
                                   fw(src.width), fw(src.height), fw(span), fw(W), fw(H), 0};
        const gcm::TextureDesc units[1] = {postTexture(src.offset, src.width, src.height, true)};
        if (Status s = writePostDraw(w, ctx, desc, t.chain[k], units); !s) return s;
    }
    // The adaptation: the ROP blends this frame's value in with weight `adaptation`; without a
    // history (the first frame) it is written as it is (no blend: the surface's old contents,
    // whatever they are, never reach the image).
    const uint32_t desc[6] = {kFpAdapt, 1, f2u(history ? adaptation : 1.0f), 0, 0, 0};
    const gcm::TextureDesc units[1] = {postTexture(t.chain.back().offset, 1, 1, true)};
    gcm::BlendDesc blend;
    if (history) {
        blend.enable = true;
        blend.srcRgb = gcm::BlendFactor::SRC_ALPHA, blend.dstRgb = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA;
        blend.srcAlpha = gcm::BlendFactor::ZERO, blend.dstAlpha = gcm::BlendFactor::ONE;
    }
    return writePostDraw(w, ctx, desc, PostTarget{t.adapted, 1, 1, true}, units, blend);
}

}  // namespace cf::render
