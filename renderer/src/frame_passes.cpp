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
    transparent = {};
    emitters.clear();
    particles.simulated.store(0, std::memory_order_relaxed);
    particles.drawn.store(0, std::memory_order_relaxed);
    particles.vertexBytes.store(0, std::memory_order_relaxed);
    std::fill(coronas.samples.begin(), coronas.samples.end(), 0u);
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

// The particles: one job per emitter in view, furthest first (FrameWork::emitters).
std::vector<ListJob> particleJobs(const PassContext& ctx, FrameWork& work) {
    std::vector<ListJob> jobs;
    if (ctx.opt.particlesHalfRes)
        jobs.push_back({"particles clear", [&ctx](alloc::SubListWriter& w, int) { return writeParticleClear(w, ctx); }});
    for (uint32_t e : work.emitters)
        jobs.push_back({"particles " + ctx.scene.emitters[e].name, [&ctx, &work, e](alloc::SubListWriter& w, int) {
                            return writeParticles(w, ctx, e, work.fv, work.t, work.particles);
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
    // The forward pass (docs/RENDERER.md "Forward pass: transparency"): into RT0 per sample with
    // the G-buffer's depth, before the resolve.
    if (opt.transparent && hasTransparent(ctx.scene))
        graph.addPass(
            "transparent",
            [&](PassBuilder& b) {
                b.read(s.depth);
                b.read(s.rt[0]);
                b.write(s.rt[0]);
            },
            [&ctx, &work](const FrameGraph&) {
                return std::vector<ListJob>{{"transparent", [&ctx, &work](alloc::SubListWriter& w, int) {
                                                 return writeTransparent(w, ctx, work.fv, work.sun, work.t, work.transparent);
                                             }}};
            });
    // The forward pass (docs/RENDERER.md "Forward pass: particles and coronas"): blended into RT0's
    // samples over the G-buffer's depth (test on, write off).
    // Half resolution: the half-size depth, the particles into a half-size target, the upsample.
    const bool particles = opt.particles && !ctx.scene.emitters.empty();
    const uint32_t Wh = halfSize(opt.width), Hh = halfSize(opt.height);
    if (particles && opt.particlesHalfRes)
        graph.addPass(
            "particles depth",
            [&](PassBuilder& b) {
                b.read(s.depth);
                s.particlesDepth = b.create({"particles' half-size depth", Wh, Hh, 1, SurfaceFormat::kRGBA16F});
            },
            oneJob("particles depth", [&ctx, &work](alloc::SubListWriter& w) { return writeParticleDepth(w, ctx, work.fv); }));
    if (particles)
        graph.addPass(
            "particles",
            [&](PassBuilder& b) {
                if (opt.particlesHalfRes) {
                    b.read(*s.particlesDepth);
                    s.particlesHalf = b.create({"particles, half size", Wh, Hh, 1, SurfaceFormat::kRGBA16F});
                } else {
                    b.read(s.depth);
                    b.write(s.rt[0]);
                }
            },
            [&ctx, &work](const FrameGraph&) { return particleJobs(ctx, work); });
    if (particles && opt.particlesHalfRes)
        graph.addPass(
            "particles composite",
            [&](PassBuilder& b) {
                b.read(s.depth);
                b.read(*s.particlesDepth);
                b.read(*s.particlesHalf);
                b.write(s.rt[0]);
            },
            oneJob("particles composite", [&ctx, &work](alloc::SubListWriter& w) { return writeParticleComposite(w, ctx, work.fv); }));
    if (opt.coronas && !work.coronas.lights.empty())
        graph.addPass(
            "coronas",
            [&](PassBuilder& b) {
                b.read(s.depth);
                b.write(s.rt[0]);
            },
            oneJob("coronas", [&ctx, &work](alloc::SubListWriter& w) { return writeCoronas(w, ctx, work.fv, work.coronas); }));
    // The resolve writes the chain's first HDR image; the post passes after it each replace s.hdr.
    auto resolved = std::make_shared<SurfaceId>(0);
    graph.addPass(
        "resolve",
        [&](PassBuilder& b) {
            b.read(s.rt[0]);
            *resolved = s.hdr = b.create({"HDR", opt.width, opt.height, 1, SurfaceFormat::kRGBA16F});
        },
        [&ctx, resolved](const FrameGraph& g) {
            return std::vector<ListJob>{{"resolve", [&ctx, target = g.offset(*resolved)](alloc::SubListWriter& w, int) {
                                             return writeResolve(w, ctx, target);
                                         }}};
        });
    declareHdrPostPasses(graph, ctx, work, s);
    // The exposure and the tone map, then the LDR passes (docs/RENDERER.md "Post chain: exposure,
    // tone map, grading, vignette"). Each output is declared before its pass so the pass's record
    // can capture it; each LDR pass reads the current `s.ldr` and makes its output the next.
    if (opt.autoExposure) {
        const SurfaceId hdr = s.hdr;
        std::vector<SurfaceId> chain;
        const auto levels = luminanceChain(opt.width, opt.height);
        for (size_t i = 0; i < levels.size(); ++i)
            chain.push_back(graph.declare({"log luminance " + std::to_string(i), levels[i].first, levels[i].second, 1, SurfaceFormat::kRGBA16F}));
        const SurfaceId adapted = graph.declare({"adapted luminance", 1, 1, 1, SurfaceFormat::kRGBA16F, true});
        s.luminance = chain.back();
        s.adapted = adapted;
        graph.addPass(
            "exposure",
            [&, hdr, adapted](PassBuilder& b) {
                b.read(hdr);
                for (SurfaceId c : chain) b.write(c);
                b.read(adapted);  // the ROP blends into the previous frames' value
                b.write(adapted);
            },
            [&ctx, &work, hdr, chain, levels, adapted](const FrameGraph& g) {
                ExposureTargets t;
                t.hdr = g.offset(hdr);
                for (size_t i = 0; i < chain.size(); ++i) t.chain.push_back({g.offset(chain[i]), levels[i].first, levels[i].second, true});
                t.adapted = g.offset(adapted);
                return std::vector<ListJob>{{"exposure", [&ctx, &work, t](alloc::SubListWriter& w, int) {
                                                 return writeExposure(w, ctx, t, work.adaptation, work.adaptationHistory);
                                             }}};
            });
    }
    {
        const SurfaceId hdr = s.hdr;
        const std::optional<SurfaceId> adapted = s.adapted;
        const SurfaceId ldr = graph.declare({"LDR", opt.width, opt.height, 1, SurfaceFormat::kA8R8G8B8});
        graph.addPass(
            "tonemap",
            [&, hdr, adapted, ldr](PassBuilder& b) {
                b.read(hdr);
                if (adapted) b.read(*adapted);
                b.write(ldr);
            },
            [&ctx, hdr, adapted, ldr](const FrameGraph& g) {
                const uint32_t h = g.offset(hdr), a = adapted ? g.offset(*adapted) : kNoSurface, l = g.offset(ldr);
                return std::vector<ListJob>{{"tonemap", [&ctx, h, a, l](alloc::SubListWriter& w, int) { return writeToneMap(w, ctx, h, a, l); }}};
            });
        s.ldr = ldr;
    }
    auto ldrPass = [&](const char* name, const char* surface, Status (*write)(alloc::SubListWriter&, const PassContext&, uint32_t, uint32_t)) {
        const SurfaceId in = s.ldr;
        const SurfaceId out = graph.declare({surface, opt.width, opt.height, 1, SurfaceFormat::kA8R8G8B8});
        graph.addPass(
            name,
            [in, out](PassBuilder& b) {
                b.read(in);
                b.write(out);
            },
            [&ctx, name, in, out, write](const FrameGraph& g) {
                const uint32_t i = g.offset(in), o = g.offset(out);
                return std::vector<ListJob>{{name, [&ctx, i, o, write](alloc::SubListWriter& w, int) { return write(w, ctx, i, o); }}};
            });
        s.ldr = out;
    };
    if (opt.grading) ldrPass("grade", "LDR graded", writeGrade);
    if (opt.vignette) ldrPass("vignette", "LDR vignette", writeVignette);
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
    if (s.luminance) graph.exportSurface(*s.luminance);  // the stats' scene luminance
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
    if (s.particlesHalf) L.particlesHalf = graph.offset(*s.particlesHalf);
    if (s.particlesDepth) L.particlesDepth = graph.offset(*s.particlesDepth);
    L.end = graph.end();
    return L;
}

}  // namespace cf::render
