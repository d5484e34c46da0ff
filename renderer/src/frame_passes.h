// The frame as a pass graph (docs/RENDERER.md "The pass graph"): the passes, the surfaces each
// creates, reads and writes, and the display-list jobs each records per frame. The graph is
// declared and compiled once per renderer (the surfaces' places do not change between frames);
// the records read the frame being built from a FrameWork the renderer refills every frame.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <vector>

#include "frame_graph.h"
#include "frame_view.h"
#include "passes/passes.h"

namespace cf::render {

// What one frame's jobs read and count. Filled by the PPU before the jobs run; the counters are
// written by the SPU jobs (atomics, or one element per light written by that light's last job).
struct FrameWork {
    FrameView fv;
    double t = 0, tPrev = 0;
    GeometrySplit split;
    std::atomic<uint64_t> visible{0}, triangles{0}, casters{0};
    std::vector<LightMode> modes;   // per light
    std::vector<uint8_t> shadowed;  // per light
    SunPlan sun;
    // The exposure's adaptation this frame: the blend weight 1 − exp(−rate · dt), and whether the
    // adapted surface holds an earlier frame's value (else this frame's is taken as it is).
    float adaptation = 1.0f;
    bool adaptationHistory = false;
    std::array<SunCasterCounts, kMaxSunCascades> sunCasters{};  // each written by its cascade's shadow job
    TransparentCounts transparent;  // written by the transparent pass's job
    std::vector<uint32_t> emitters;  // the emitters in view, furthest first: one particle job each
    ParticleCounts particles;
    // The coronas: set up once per renderer, their fades carried from frame to frame (reset()
    // keeps them; the renderer moves them on before each frame).
    CoronaWork coronas;
    // The film grain's frame key (grain::frameKey) and, on the SPUs, its handoff: the ticket the
    // labels carry (1, 2, … per renderer, so a label left by an earlier frame never matches).
    uint32_t grainKey = 0;
    GrainHandoff grain;

    void reset(const FrameView& view, double time, double timePrev, GeometrySplit geometry, size_t lights);
};

// The frame's surfaces in the graph.
struct FrameSurfaces {
    SurfaceId rt[4] = {}, depth = 0;
    // The post chain's current images: the resolve creates `hdr` (RGBA16F, linear radiance) and
    // each HDR post pass after it replaces it with the surface it writes; the tone map reads the
    // last one (frame.exr) and creates `ldr`, which each LDR pass after it replaces in the same
    // way; the last `ldr` is frame.png.
    SurfaceId hdr = 0, ldr = 0;
    // The exposure pass (RenderOptions::autoExposure): the chain's 1 × 1 level (this frame's mean
    // log luminance, hi + lo in r, g) and the persistent adapted luminance (r).
    std::optional<SurfaceId> luminance, adapted;
    std::vector<SurfaceId> shadowMaps;  // per shadow candidate light, in light order
    std::vector<SurfaceId> sunMaps;     // per shadowed sun cascade, nearest first
    std::optional<SurfaceId> sunShadow;  // RenderOptions::sunShadowLayer
    std::optional<SurfaceId> particlesHalf, particlesDepth;  // RenderOptions::particlesHalfRes
};

// Declares the passes — setup, geometry, sky, lights (with the shadow maps between each spot's
// query and its shading), the sun's, transparent, resolve, exposure, tone map, grading,
// vignette — into `graph` (not compiled). `ctx` and `work` must outlive the graph's records.
FrameSurfaces declareFramePasses(FrameGraph& graph, const PassContext& ctx, FrameWork& work);

// frame_post.cpp: the HDR post passes after the resolve — motion blur, depth of field, bloom, each
// when its RenderOptions switch is on — each reading `s.hdr` and replacing it with the image it
// creates (docs/RENDERER.md "Post chain").
void declareHdrPostPasses(FrameGraph& graph, const PassContext& ctx, FrameWork& work, FrameSurfaces& s);

// The surface layout the passes address, from the compiled graph.
Layout layoutFromGraph(const FrameGraph& graph, const FrameSurfaces& surfaces, const RenderOptions& opt);

}  // namespace cf::render
