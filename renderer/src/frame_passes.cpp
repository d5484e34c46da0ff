#include "frame_passes.h"

#include <algorithm>
#include <memory>
#include <string>

#include "common/check.h"
#include "programs.h"

namespace cf::render {

using display::ListJob;

void FrameWork::reset(const FrameView& view, double time, double timePrev, GeometrySplit geometry, size_t lights) {
    fv = view;
    t = time;
    tPrev = timePrev;
    split = std::move(geometry);
    visible.store(0, std::memory_order_relaxed);
    triangles.store(0, std::memory_order_relaxed);
    casters.store(0, std::memory_order_relaxed);
    modes.assign(lights, LightMode::kCulled);
    shadowed.assign(lights, 0);
    sunCasters = {};
}

namespace {

// The geometry jobs: the PPU's split, one job per part.
std::vector<ListJob> geometryJobs(const PassContext& ctx, FrameWork& work) {
    std::vector<ListJob> jobs;
    for (size_t j = 0; j < work.split.parts.size(); ++j)
        jobs.push_back({"geometry " + std::to_string(j), [&ctx, &work, j](alloc::SubListWriter& w, int) {
                            return writeGeometry(w, ctx, work.split.parts[j], work.fv, work.t, work.tPrev, work.visible, work.triangles);
                        }});
    return jobs;
}

// The lights: one job each, out of order on the SPUs like every other list. A shadow-casting spot
// takes three slots: its query, then its shadow map (its own job, under conditional rendering on
// that query), then its shading.
std::vector<ListJob> lightJobs(const PassContext& ctx, FrameWork& work) {
    std::vector<ListJob> jobs;
    const size_t lightCount = ctx.opt.lights ? ctx.scene.lights.size() : 0;
    for (size_t i = 0; i < lightCount; ++i) {
        const uint32_t li = static_cast<uint32_t>(i);
        if (!shadowCandidate(ctx.scene, ctx.opt, li)) {
            jobs.push_back({"light " + std::to_string(i), [&ctx, &work, li](alloc::SubListWriter& w, int) -> Status {
                                Status s = writeLightState(w, ctx);
                                if (s) s = writeLight(w, ctx, li, work.fv, LightPart::kWhole);
                                work.modes[li] = planLight(ctx, li, work.fv).mode;
                                return s;
                            }});
            continue;
        }
        jobs.push_back({"light " + std::to_string(i) + " query", [&ctx, &work, li](alloc::SubListWriter& w, int) -> Status {
                            Status s = writeLightState(w, ctx);
                            return s ? writeLight(w, ctx, li, work.fv, LightPart::kBeforeShade) : s;
                        }});
        jobs.push_back({"shadow map " + std::to_string(i), [&ctx, &work, li](alloc::SubListWriter& w, int) -> Status {
                            uint64_t n = 0;
                            Status s = writeShadowMap(w, ctx, li, work.fv, work.t, n);
                            work.casters.fetch_add(n, std::memory_order_relaxed);
                            return s;
                        }});
        jobs.push_back({"light " + std::to_string(i) + " shade", [&ctx, &work, li](alloc::SubListWriter& w, int) -> Status {
                            Status s = writeLightState(w, ctx);
                            if (s) s = writeLight(w, ctx, li, work.fv, LightPart::kShade);
                            const LightPlan plan = planLight(ctx, li, work.fv);
                            work.modes[li] = plan.mode;
                            work.shadowed[li] = plan.mode != LightMode::kCulled && plan.shadowStrength > 0.0f;
                            return s;
                        }});
    }
    return jobs;
}

// The sun's jobs: the mask; per cascade, its shadow map (shadowed cascades) and its shading. A
// cascade with no depth of its own (splits closer than one depth step) writes nothing.
std::vector<ListJob> sunMaskJobs(const PassContext& ctx, FrameWork& work) {
    if (!work.sun.enabled || !work.sun.mask) return {};
    return {{"sun mask", [&ctx](alloc::SubListWriter& w, int) { return writeSunMask(w, ctx); }}};
}

std::vector<ListJob> sunMapJobs(const PassContext& ctx, FrameWork& work, uint32_t i) {
    if (!work.sun.enabled || i >= work.sun.count || !work.sun.cascades[i].shadowed || work.sun.cascades[i].empty) return {};
    const uint32_t map = i < ctx.res.sunMaps.size() ? ctx.res.sunMaps[i] : 0;
    return {{"sun cascade " + std::to_string(i) + " shadow map", [&ctx, &work, i, map](alloc::SubListWriter& w, int) {
                 return writeSunShadowMap(w, ctx, work.sun, i, map, work.fv, work.t, work.sunCasters[i]);
             }}};
}

std::vector<ListJob> sunCascadeJobs(const PassContext& ctx, FrameWork& work, uint32_t i) {
    std::vector<ListJob> jobs;
    if (!work.sun.enabled || i >= work.sun.count) return jobs;
    if (i == 0 && ctx.res.layout.sunShadow != 0)
        jobs.push_back({"sun shadow clear", [&ctx](alloc::SubListWriter& w, int) { return writeSunShadowClear(w, ctx); }});
    if (work.sun.cascades[i].empty) return jobs;
    const uint32_t map = i < ctx.res.sunMaps.size() ? ctx.res.sunMaps[i] : 0;
    jobs.push_back({"sun cascade " + std::to_string(i), [&ctx, &work, i, map](alloc::SubListWriter& w, int) {
                        return writeSunCascade(w, ctx, work.sun, i, map, work.fv);
                    }});
    return jobs;
}

// A pass of one job.
template <typename Write>
FrameGraph::Record oneJob(const char* name, Write write) {
    return [name, write](const FrameGraph&) {
        return std::vector<ListJob>{{name, [write](alloc::SubListWriter& w, int) { return write(w); }}};
    };
}

}  // namespace

FrameSurfaces declareFramePasses(FrameGraph& graph, const PassContext& ctx, FrameWork& work) {
    const RenderOptions& opt = ctx.opt;
    FrameSurfaces s;
    const char* const rtNames[4] = {"RT0 light accumulation", "RT1 normal", "RT2 motion, specular", "RT3 albedo, sun occlusion"};
    graph.addPass(
        "setup",
        [&](PassBuilder& b) {
            for (int i = 0; i < 4; ++i) s.rt[i] = b.create({rtNames[i], opt.width, opt.height, opt.msaa, SurfaceFormat::kA8R8G8B8});
            s.depth = b.create({"depth, stencil", opt.width, opt.height, opt.msaa, SurfaceFormat::kD24S8});
        },
        oneJob("setup", [&ctx](alloc::SubListWriter& w) { return writeSetup(w, ctx); }));
    graph.addPass(
        "geometry",
        [&](PassBuilder& b) {
            b.read(s.depth);
            for (SurfaceId rt : s.rt) b.write(rt);
            b.write(s.depth);
        },
        [&ctx, &work](const FrameGraph&) { return geometryJobs(ctx, work); });
    graph.addPass(
        "sky",
        [&](PassBuilder& b) {
            b.read(s.depth);
            for (SurfaceId rt : s.rt) b.write(rt);
        },
        oneJob("sky", [&ctx](alloc::SubListWriter& w) { return writeSky(w, ctx); }));
    graph.addPass(
        "lights",
        [&](PassBuilder& b) {
            for (uint32_t i = 0; i < ctx.scene.lights.size(); ++i)
                if (shadowCandidate(ctx.scene, opt, i))
                    s.shadowMaps.push_back(
                        b.create({"shadow map " + std::to_string(i), kShadowMapSize, kShadowMapSize, 1, SurfaceFormat::kD24S8}));
            for (SurfaceId rt : s.rt) b.read(rt);
            b.read(s.depth);
            b.write(s.rt[0]);
            b.write(s.depth);  // the volumes' stencil marks
        },
        [&ctx, &work](const FrameGraph&) { return lightJobs(ctx, work); });
    if (sunEnabled(ctx.scene, opt)) {
        // The sun (docs/RENDERER.md "The sun"): the mask's pass, then per cascade a pass for its
        // shadow map and one for its shading, so each has its own counters and times. A cascade's
        // map lives from its map pass to its shading: the next cascade's map can take its memory.
        if (opt.sunMask && !opt.reference)
            graph.addPass(
                "sun mask",
                [&](PassBuilder& b) {
                    b.read(s.depth);
                    b.read(s.rt[3]);
                    b.write(s.depth);  // the mask's stencil bit
                },
                [&ctx, &work](const FrameGraph&) { return sunMaskJobs(ctx, work); });
        const uint32_t cascades = std::clamp(opt.sunCascades, 1u, kMaxSunCascades);
        for (uint32_t i = 0; i < cascades; ++i) {
            const std::string name = "sun cascade " + std::to_string(i);
            const bool shadowed = i + 1 < cascades;
            if (shadowed) {
                graph.addPass(
                    name + " map",
                    [&, i, name](PassBuilder& b) {
                        const uint32_t S = sunCascadeMapSize(i);
                        s.sunMaps.push_back(b.create({name + " map", S, S, 1, SurfaceFormat::kD24S8}));
                    },
                    [&ctx, &work, i](const FrameGraph&) { return sunMapJobs(ctx, work, i); });
            }
            graph.addPass(
                name,
                [&, i, shadowed](PassBuilder& b) {
                    if (shadowed) b.read(s.sunMaps[i]);
                    for (SurfaceId rt : s.rt) b.read(rt);
                    b.read(s.depth);
                    b.write(s.rt[0]);
                    // The sun.shadow layer: cleared by the first cascade's pass, added to by each.
                    if (opt.sunShadowLayer && i == 0)
                        s.sunShadow = b.create({"sun shadow", opt.width, opt.height, opt.msaa, SurfaceFormat::kA8R8G8B8});
                    else if (s.sunShadow)
                        b.write(*s.sunShadow);
                },
                [&ctx, &work, i](const FrameGraph&) { return sunCascadeJobs(ctx, work, i); });
        }
    }
    graph.addPass(
        "resolve",
        [&](PassBuilder& b) {
            b.read(s.rt[0]);
            s.hdr = b.create({"HDR", opt.width, opt.height, 1, SurfaceFormat::kRGBA16F});
        },
        oneJob("resolve", [&ctx](alloc::SubListWriter& w) { return writeResolve(w, ctx); }));
    // Each LDR pass writes a surface its setup creates: the record reads the id from a holder the
    // setup fills (the setup runs inside addPass, the record per frame after compile).
    auto toneMapped = std::make_shared<SurfaceId>();
    graph.addPass(
        "tonemap",
        [&](PassBuilder& b) {
            b.read(s.hdr);
            s.ldr = *toneMapped = b.create({"LDR", opt.width, opt.height, 1, SurfaceFormat::kA8R8G8B8});
        },
        [&ctx, toneMapped](const FrameGraph& g) {
            const uint32_t target = g.offset(*toneMapped);
            return std::vector<ListJob>{{"tonemap", [&ctx, target](alloc::SubListWriter& w, int) { return writeToneMap(w, ctx, target); }}};
        });
    // Film grain, the last LDR pass: on the RSX, or on the SPUs behind a semaphore handshake
    // (passes/grain.cpp).
    if (opt.grain) {
        const SurfaceId source = s.ldr;
        auto grained = std::make_shared<SurfaceId>();
        graph.addPass(
            "grain",
            [&](PassBuilder& b) {
                b.read(source);
                s.ldr = *grained = b.create({"LDR grain", opt.width, opt.height, 1, SurfaceFormat::kA8R8G8B8});
            },
            [&ctx, &work, source, grained](const FrameGraph& g) {
                const uint32_t from = g.offset(source), to = g.offset(*grained);
                if (ctx.opt.grainOn == RenderOptions::GrainOn::kRsx)
                    return std::vector<ListJob>{{"grain", [&ctx, &work, from, to](alloc::SubListWriter& w, int) {
                                                     return writeGrainRsx(w, ctx, from, to, work.grainKey);
                                                 }}};
                return std::vector<ListJob>{{"grain", [&ctx, &work, from, to](alloc::SubListWriter& w, int) {
                                                 return writeGrainSpu(w, ctx, from, to, work.grain.ticket);
                                             }}};
            });
    }
    // The host reads the image, the resolved HDR image and every G-buffer layer after the frame.
    for (SurfaceId rt : s.rt) graph.exportSurface(rt);
    graph.exportSurface(s.depth);
    graph.exportSurface(s.hdr);
    graph.exportSurface(s.ldr);
    if (opt.sunMapsReadBack)
        for (SurfaceId m : s.sunMaps) graph.exportSurface(m);
    if (s.sunShadow) graph.exportSurface(*s.sunShadow);
    return s;
}

Layout layoutFromGraph(const FrameGraph& graph, const FrameSurfaces& s, const RenderOptions& opt) {
    Layout L;
    L.sx = opt.msaa >= 2 ? 2 : 1;
    L.sy = opt.msaa == 4 ? 2 : 1;
    L.colorPitch = opt.width * L.sx * 4;
    L.zetaPitch = L.colorPitch;
    for (int i = 0; i < 4; ++i) L.rt[i] = graph.offset(s.rt[i]);
    L.zeta = graph.offset(s.depth);
    L.hdr = graph.offset(s.hdr);
    L.ldr = graph.offset(s.ldr);
    if (s.sunShadow) L.sunShadow = graph.offset(*s.sunShadow);
    L.end = graph.end();
    return L;
}

}  // namespace cf::render
