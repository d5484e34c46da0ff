// The HDR post chain's draws (docs/RENDERER.md "Post chain"): motion blur, depth of field and
// bloom, each a few full-screen triangles into RGBA16F images the frame graph placed, with the
// program's descriptor embedded beside the draw that reads it. The programs are post_programs.cpp's.
#include <initializer_list>
#include <vector>

#include "passes/commands.h"
#include "passes/post_draw.h"

#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;

namespace {

constexpr uint32_t kHalf4 = gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT;

gcm::TextureDesc imageTexture(const PostImage& im, bool linear) {
    return textureDesc(GpuTexture{im.offset, im.width, im.height, 1}, linear, gcm::TextureWrap::CLAMP_TO_EDGE, kHalf4);
}

// A G-buffer layer as the post programs read it: super-sampled, nearest (sample 0 of pixel (x, y)
// is texel (x · sx, y · sy)). RT2 (A8R8G8B8) or the depth (DEPTH24_D8, raw).
gcm::TextureDesc gbufferTexture(const PassContext& ctx, uint32_t offset, uint32_t format) {
    const Layout& L = ctx.res.layout;
    return textureDesc(GpuTexture{offset, ctx.opt.width * L.sx, ctx.opt.height * L.sy, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE, format);
}

// A program descriptor: id, count, then `constants` (vec4s) as words.
std::vector<uint32_t> descriptor(uint32_t program, std::initializer_list<float> constants) {
    std::vector<uint32_t> d{program, static_cast<uint32_t>((constants.size() + 3) / 4)};
    for (float c : constants) d.push_back(f2u(c));
    d.resize(2 + size_t{d[1]} * 4, 0);
    return d;
}

// The inverse projection's z and w rows (a pixel's view depth from its stored depth).
void pushDepthRows(std::vector<uint32_t>& d, const FrameView& fv) {
    std::vector<float> rows;
    pushRows(rows, fv.invProj);
    for (int i = 8; i < 16; ++i) d.push_back(f2u(rows[static_cast<size_t>(i)]));
    d[1] += 2;
}

// One full-screen triangle of `desc` into the RGBA16F `target` (post_draw.h): no depth, stencil,
// blend or culling, every channel written, `units` bound from unit 0.
Status drawInto(alloc::SubListWriter& w, const PassContext& ctx, const PostImage& target, const std::vector<uint32_t>& desc,
                std::initializer_list<gcm::TextureDesc> units) {
    return writePostDraw(w, ctx, desc, PostTarget{target.offset, target.width, target.height, true},
                         std::span<const gcm::TextureDesc>(units.begin(), units.size()));
}

float f(uint32_t v) { return static_cast<float>(v); }

}  // namespace

Status writeMotionTileMax(alloc::SubListWriter& w, const PassContext& ctx, const MotionBlurImages& im) {
    const RenderOptions& opt = ctx.opt;
    const Layout& L = ctx.res.layout;
    const auto desc = descriptor(kFpMotionTileMax, {f(opt.width), f(opt.height), f(L.sx), f(L.sy), f(kMotionTile), opt.motionBlurScale,
                                                    opt.motionBlurMax, 0});
    return drawInto(w, ctx, im.tileMax, desc, {gbufferTexture(ctx, L.rt[2], gcm::TextureFormat::A8R8G8B8)});
}

Status writeMotionNeighbourMax(alloc::SubListWriter& w, const PassContext& ctx, const MotionBlurImages& im) {
    const auto desc = descriptor(kFpMotionNeighbourMax, {f(im.tileMax.width), f(im.tileMax.height), 0, 0});
    return drawInto(w, ctx, im.neighbourMax, desc, {imageTexture(im.tileMax, false)});
}

Status writeMotionBlur(alloc::SubListWriter& w, const PassContext& ctx, const MotionBlurImages& im, const FrameView& fv) {
    const RenderOptions& opt = ctx.opt;
    const Layout& L = ctx.res.layout;
    auto desc = descriptor(kFpMotionBlur, {f(opt.width), f(opt.height), f(L.sx), f(L.sy), f(kMotionTile), opt.motionBlurScale,
                                           opt.motionBlurMax, f(kMotionBlurTaps)});
    pushDepthRows(desc, fv);
    for (float v : {f(im.neighbourMax.width), f(im.neighbourMax.height), 0.0f, 0.0f}) desc.push_back(f2u(v));
    desc[1] += 1;
    return drawInto(w, ctx, im.out, desc,
                    {imageTexture(im.source, false), gbufferTexture(ctx, L.rt[2], gcm::TextureFormat::A8R8G8B8),
                     imageTexture(im.neighbourMax, false), gbufferTexture(ctx, L.zeta, gcm::TextureFormat::DEPTH24_D8)});
}

namespace {

// The depth-of-field programs' shared constants after the first vec4: the depth rows, then the
// focus, the CoC's scale and limit (RenderOptions::aperture at 720 lines).
void pushCoc(std::vector<uint32_t>& d, const PassContext& ctx, const FrameView& fv) {
    pushDepthRows(d, fv);
    const float scale = ctx.opt.aperture * static_cast<float>(ctx.opt.height) / 720.0f;
    for (float v : {ctx.opt.focusDistance, scale, scale, 0.0f}) d.push_back(f2u(v));
    d[1] += 1;
}

}  // namespace

Status writeDofDownsample(alloc::SubListWriter& w, const PassContext& ctx, const DofImages& im, const FrameView& fv) {
    const Layout& L = ctx.res.layout;
    auto desc = descriptor(kFpDofDownsample, {f(ctx.opt.width), f(ctx.opt.height), f(L.sx), f(L.sy)});
    pushCoc(desc, ctx, fv);
    return drawInto(w, ctx, im.half, desc, {imageTexture(im.source, false), gbufferTexture(ctx, L.zeta, gcm::TextureFormat::DEPTH24_D8)});
}

Status writeDofBlur(alloc::SubListWriter& w, const PassContext& ctx, const DofImages& im) {
    const auto desc = descriptor(kFpDofBlur, {f(im.half.width), f(im.half.height), 0, 0});
    return drawInto(w, ctx, im.blurred, desc, {imageTexture(im.half, false)});
}

Status writeDofComposite(alloc::SubListWriter& w, const PassContext& ctx, const DofImages& im, const FrameView& fv) {
    const Layout& L = ctx.res.layout;
    auto desc = descriptor(kFpDofComposite, {f(ctx.opt.width), f(ctx.opt.height), f(L.sx), f(L.sy)});
    pushCoc(desc, ctx, fv);
    return drawInto(w, ctx, im.out, desc,
                    {imageTexture(im.source, false), imageTexture(im.blurred, true), gbufferTexture(ctx, L.zeta, gcm::TextureFormat::DEPTH24_D8)});
}

Status writeBloomBright(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im) {
    const auto desc = descriptor(kFpBloomBright, {f(im.source.width), f(im.source.height), ctx.opt.bloomThreshold, 0});
    return drawInto(w, ctx, im.level[0], desc, {imageTexture(im.source, false)});
}

Status writeBloomDown(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im, uint32_t level) {
    CHECK(level >= 1 && level < kBloomLevels);
    const PostImage& src = im.level[level - 1];
    const auto desc = descriptor(kFpBloomDown, {1.0f / f(src.width), 1.0f / f(src.height), 0, 0});
    return drawInto(w, ctx, im.level[level], desc, {imageTexture(src, true)});
}

Status writeBloomBlur(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im, uint32_t level, bool across) {
    CHECK(level < kBloomLevels);
    const PostImage& src = across ? im.level[level] : im.temp[level];
    const PostImage& dst = across ? im.temp[level] : im.level[level];
    const auto desc = descriptor(kFpBloomBlur, {across ? 1.0f / f(src.width) : 0.0f, across ? 0.0f : 1.0f / f(src.height), f(src.width),
                                                f(src.height)});
    return drawInto(w, ctx, dst, desc, {imageTexture(src, false)});
}

Status writeBloomUp(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im, uint32_t level) {
    CHECK(level + 1 < kBloomLevels);
    const PostImage& below = level + 2 == kBloomLevels ? im.level[level + 1] : im.temp[level + 1];
    const auto desc = descriptor(kFpBloomAdd, {1.0f, 1.0f, f(im.level[level].width), f(im.level[level].height)});
    return drawInto(w, ctx, im.temp[level], desc, {imageTexture(im.level[level], false), imageTexture(below, true)});
}

Status writeBloomComposite(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im) {
    // The sum of the levels is kBloomLevels images' worth of light: the intensity scales their mean.
    const float scale = ctx.opt.bloomIntensity / static_cast<float>(kBloomLevels);
    const auto desc = descriptor(kFpBloomAdd, {1.0f, scale, f(im.source.width), f(im.source.height)});
    return drawInto(w, ctx, im.out, desc, {imageTexture(im.source, false), imageTexture(im.temp[0], true)});
}

}  // namespace cf::render
