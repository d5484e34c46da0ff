// The HDR post passes of the frame graph (docs/RENDERER.md "Post chain"): between the resolve and
// the tone map, in the order the exposure wants them — motion blur and depth of field on the
// scene's radiance as the camera saw it, then bloom, so what the lens smeared also glows. Each is
// one pass of several jobs (one draw each); every image it creates is an RGBA16F transient, so
// the graph lets the next pass's images take the memory of the ones nobody reads any more.
#include <memory>
#include <string>

#include "frame_passes.h"
#include "programs.h"

namespace cf::render {

using display::ListJob;

namespace {

uint32_t ceilDiv(uint32_t a, uint32_t b) { return (a + b - 1) / b; }

PostImage imageOf(const FrameGraph& g, SurfaceId id) {
    const SurfaceDesc& d = g.surface(id);
    return {g.offset(id), d.width, d.height};
}

template <typename Write>
ListJob job(std::string name, Write write) {
    return {std::move(name), [write](alloc::SubListWriter& w, int) { return write(w); }};
}

SurfaceDesc hdrImage(std::string name, uint32_t width, uint32_t height) {
    return {std::move(name), width, height, 1, SurfaceFormat::kRGBA16F};
}

}  // namespace

void declareHdrPostPasses(FrameGraph& graph, const PassContext& ctx, FrameWork& work, FrameSurfaces& s) {
    const RenderOptions& opt = ctx.opt;
    const uint32_t W = opt.width, H = opt.height;
    if (opt.motionBlur) {
        // RT2's motion (sample 0) → per 16 × 16 tile the longest → the neighbourhood's longest →
        // the gather along it (McGuire et al. 2012).
        struct Ids {
            SurfaceId source = 0, tileMax = 0, neighbourMax = 0, out = 0;
        };
        auto ids = std::make_shared<Ids>();
        graph.addPass(
            "motion blur",
            [&, ids](PassBuilder& b) {
                b.read(s.hdr);
                b.read(s.rt[2]);
                b.read(s.depth);
                ids->source = s.hdr;
                const uint32_t tw = ceilDiv(W, kMotionTile), th = ceilDiv(H, kMotionTile);
                ids->tileMax = b.create(hdrImage("motion tile max", tw, th));
                ids->neighbourMax = b.create(hdrImage("motion neighbour max", tw, th));
                ids->out = s.hdr = b.create(hdrImage("HDR motion blurred", W, H));
            },
            [&ctx, &work, ids](const FrameGraph& g) {
                const MotionBlurImages im{imageOf(g, ids->source), imageOf(g, ids->tileMax), imageOf(g, ids->neighbourMax), imageOf(g, ids->out)};
                return std::vector<ListJob>{
                    job("motion blur tile max", [&ctx, im](alloc::SubListWriter& w) { return writeMotionTileMax(w, ctx, im); }),
                    job("motion blur neighbour max", [&ctx, im](alloc::SubListWriter& w) { return writeMotionNeighbourMax(w, ctx, im); }),
                    job("motion blur gather", [&ctx, &work, im](alloc::SubListWriter& w) { return writeMotionBlur(w, ctx, im, work.fv); })};
            });
    }
    if (opt.dof) {
        // Colour and CoC at half resolution → the disc gather there → the full-resolution composite.
        struct Ids {
            SurfaceId source = 0, half = 0, blurred = 0, out = 0;
        };
        auto ids = std::make_shared<Ids>();
        graph.addPass(
            "depth of field",
            [&, ids](PassBuilder& b) {
                b.read(s.hdr);
                b.read(s.depth);
                ids->source = s.hdr;
                ids->half = b.create(hdrImage("DoF half", ceilDiv(W, 2), ceilDiv(H, 2)));
                ids->blurred = b.create(hdrImage("DoF blurred", ceilDiv(W, 2), ceilDiv(H, 2)));
                ids->out = s.hdr = b.create(hdrImage("HDR depth of field", W, H));
            },
            [&ctx, &work, ids](const FrameGraph& g) {
                const DofImages im{imageOf(g, ids->source), imageOf(g, ids->half), imageOf(g, ids->blurred), imageOf(g, ids->out)};
                return std::vector<ListJob>{
                    job("depth of field downsample", [&ctx, &work, im](alloc::SubListWriter& w) { return writeDofDownsample(w, ctx, im, work.fv); }),
                    job("depth of field blur", [&ctx, im](alloc::SubListWriter& w) { return writeDofBlur(w, ctx, im); }),
                    job("depth of field composite", [&ctx, &work, im](alloc::SubListWriter& w) { return writeDofComposite(w, ctx, im, work.fv); })};
            });
    }
    if (opt.bloom) {
        struct Ids {
            SurfaceId source = 0, out = 0;
            std::array<SurfaceId, kBloomLevels> level{}, temp{};
        };
        auto ids = std::make_shared<Ids>();
        graph.addPass(
            "bloom",
            [&, ids](PassBuilder& b) {
                b.read(s.hdr);
                ids->source = s.hdr;
                uint32_t w = W, h = H;
                for (uint32_t i = 0; i < kBloomLevels; ++i) {
                    w = ceilDiv(w, 2), h = ceilDiv(h, 2);
                    const std::string n = "bloom 1/" + std::to_string(2u << i);
                    ids->level[i] = b.create(hdrImage(n, w, h));
                    ids->temp[i] = b.create(hdrImage(n + " sum", w, h));
                }
                ids->out = s.hdr = b.create(hdrImage("HDR bloom", W, H));
            },
            [&ctx, ids](const FrameGraph& g) {
                BloomImages im;
                im.source = imageOf(g, ids->source);
                im.out = imageOf(g, ids->out);
                for (uint32_t i = 0; i < kBloomLevels; ++i) im.level[i] = imageOf(g, ids->level[i]), im.temp[i] = imageOf(g, ids->temp[i]);
                std::vector<ListJob> jobs;
                jobs.push_back(job("bloom bright pass", [&ctx, im](alloc::SubListWriter& w) { return writeBloomBright(w, ctx, im); }));
                for (uint32_t i = 1; i < kBloomLevels; ++i)
                    jobs.push_back(job("bloom downsample " + std::to_string(i),
                                       [&ctx, im, i](alloc::SubListWriter& w) { return writeBloomDown(w, ctx, im, i); }));
                // The 1/2 level is not blurred: its tent into 1/4 and the bilinear upsample soften
                // it enough, and at a quarter of the frame's pixels its blur would cost the most.
                for (uint32_t i = 1; i < kBloomLevels; ++i)
                    for (bool across : {true, false})
                        jobs.push_back(job("bloom blur " + std::to_string(i) + (across ? " across" : " down"),
                                           [&ctx, im, i, across](alloc::SubListWriter& w) { return writeBloomBlur(w, ctx, im, i, across); }));
                for (uint32_t i = kBloomLevels - 1; i-- > 0;)
                    jobs.push_back(
                        job("bloom up " + std::to_string(i), [&ctx, im, i](alloc::SubListWriter& w) { return writeBloomUp(w, ctx, im, i); }));
                jobs.push_back(job("bloom composite", [&ctx, im](alloc::SubListWriter& w) { return writeBloomComposite(w, ctx, im); }));
                return jobs;
            });
    }
}

}  // namespace cf::render
