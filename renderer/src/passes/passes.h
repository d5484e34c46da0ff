// The frame's passes (docs/RENDERER.md "The passes"): each writes display-list jobs for the SPUs,
// one file per pass. A pass gets what it reads explicitly: the scene, the options and the frame's
// GPU resources (PassContext, all read-only and shared by every job of the frame), the frame's
// view, and the sub-list writer of its job.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "allocator/allocator.h"
#include "common/error.h"
#include "display/labels.h"
#include "gpu_emu/rsx.h"
#include "jobs/job.h"
#include "renderer/frame.h"
#include "renderer/scene.h"

#include "frame_resources.h"
#include "frame_view.h"
#include "sun_cascades.h"

namespace cf::render {

// A back-end label written at the end of each pass, its value the pass's index in the frame graph
// (frame_graph.h appends it): the RSX's own record of when a pass ended (the observer turns it
// into per-pass times and counters). The label map owns its number.
inline constexpr uint32_t kPassLabel = display::labels::kPassEnd;

// Light i's occlusion query lands in report entry kFirstLightReport + i (local report area).
inline constexpr uint32_t kFirstLightReport = 16;
inline constexpr uint32_t kMaxLights = gpu::kReportCount - kFirstLightReport;

struct PassContext {
    const Scene& scene;
    const RenderOptions& opt;
    const FrameResources& res;
};

// setup.cpp: the G-buffer's surfaces and their clears.
Status writeSetup(alloc::SubListWriter& w, const PassContext& ctx);

// geometry.cpp. The PPU's part: the drawable objects ordered front to back (early depth
// rejection), split over the geometry jobs by triangle count.
struct GeometrySplit {
    size_t objects = 0;                          // drawable objects (a mesh in range)
    std::vector<std::vector<uint32_t>> parts;    // per geometry job, its objects in order
};
GeometrySplit splitGeometry(const PassContext& ctx, const FrameView& fv, double t);
// A geometry job: culls its objects against the frustum and draws the visible ones into the
// G-buffer; counts them and their triangles.
Status writeGeometry(alloc::SubListWriter& w, const PassContext& ctx, std::span<const uint32_t> objects, const FrameView& fv,
                     double t, double tPrev, std::atomic<uint64_t>& visible, std::atomic<uint64_t>& triangles);

// sky.cpp: the pixels no geometry covered.
Status writeSky(alloc::SubListWriter& w, const PassContext& ctx);

// lights.cpp. How a light is drawn (docs/RENDERER.md "Lights").
enum class LightMode : uint8_t { kCulled, kStencil, kDepthBoundsOnly, kInside, kFullScreen };
// A light's passes, split so a shadow map job can sit between its query and its shading.
enum class LightPart : uint8_t { kWhole, kBeforeShade, kShade };
struct LightPlan {
    LightMode mode = LightMode::kCulled;
    float radius = 0, angular = 0;
    glm::vec3 viewCentre{0};
    float shadowStrength = 0;  // > 0: the shadowed program and a shadow map
    glm::mat4 shadowViewProj{1};
};
LightPlan planLight(const PassContext& ctx, uint32_t index, const FrameView& fv);
// The state every light job starts with: RT0 only, additive, the G-buffer on units 0–3.
// `mrt1`: a second colour target beside RT0 (the sun's sun.shadow layer), added to like it; 0 = none.
Status writeLightState(alloc::SubListWriter& w, const PassContext& ctx, uint32_t mrt1 = 0);
Status writeLight(alloc::SubListWriter& w, const PassContext& ctx, uint32_t index, const FrameView& fv, LightPart part);

// shadow_maps.cpp: light `index`'s shadow map, with its casters counted.
Status writeShadowMap(alloc::SubListWriter& w, const PassContext& ctx, uint32_t index, const FrameView& fv, double t,
                      uint64_t& casters);

// sun.cpp: the sun (docs/RENDERER.md "The sun"), planned on the PPU once per frame.
struct SunCascadePlan {
    CascadeFit fit;
    bool shadowed = false;
    uint32_t taps = 0;        // PCF taps: 12, 8 or 4
    bool reduced = false;     // one lighting equation per pixel
    float casterBias = 1.0f;  // scales the casters' size thresholds
    float dbMin = 0, dbMax = 1;  // the cascade's window depth range (depth bounds)
    bool empty = false;          // no 24-bit depth falls in its range: its jobs write nothing
};
struct SunPlan {
    bool enabled = false;
    uint32_t count = 0;
    std::vector<float> splits;
    std::array<SunCascadePlan, kMaxSunCascades> cascades{};
    glm::vec3 towardsSunView{0, 0, 1};
    glm::vec3 radiance{0};
    float intensity = 0;  // this frame's (with lightning)
    // The optimisations in force (RenderOptions; the reference turns every one off): the mask,
    // the cascades' depth bounds, caster culling, and the PCF taps split among the samples
    // (`allTaps`: every sample takes every tap of its cascade).
    bool mask = true, depthBounds = true, casterCulling = true, allTaps = false;
};
// Per cascade, its shadow job's caster culling (written by that job only).
struct SunCasterCounts {
    uint64_t considered = 0, culledFrustum = 0, culledReach = 0, culledSize = 0, drawn = 0;
};
// The scene's extent at time 0, fixed for the run: the cascades' light-space depth range. The
// renderer computes it once.
Bounds sunSceneBounds(const Scene& scene);
// The map size of cascade `cascade` (its quality row; the furthest cascade has no map).
uint32_t sunCascadeMapSize(uint32_t cascade);
// The sun runs in this frame's options and scene (a sun with intensity, opt.sun).
bool sunEnabled(const Scene& scene, const RenderOptions& opt);
// `sceneBounds`: sunSceneBounds(ctx.scene), computed once per renderer.
SunPlan planSun(const PassContext& ctx, const Camera& camera, const FrameView& fv, double t, const Bounds& sceneBounds);
// The mask: stencil bit kSunStencilBit where any sample's baked sun occlusion is above 0.
inline constexpr uint32_t kSunStencilBit = 0x80;
Status writeSunMask(alloc::SubListWriter& w, const PassContext& ctx);
Status writeSunShadowMap(alloc::SubListWriter& w, const PassContext& ctx, const SunPlan& plan, uint32_t cascade, uint32_t mapOffset,
                         const FrameView& fv, double t, SunCasterCounts& counts);
Status writeSunCascade(alloc::SubListWriter& w, const PassContext& ctx, const SunPlan& plan, uint32_t cascade, uint32_t mapOffset,
                       const FrameView& fv);
// The sun.shadow layer (RenderOptions::sunShadowLayer) cleared to 0: no sun where no cascade writes.
Status writeSunShadowClear(alloc::SubListWriter& w, const PassContext& ctx);

// resolve.cpp, tone_map.cpp: the post chain (provisional). The tone map writes the LDR surface at
// `target`.
Status writeResolve(alloc::SubListWriter& w, const PassContext& ctx);
Status writeToneMap(alloc::SubListWriter& w, const PassContext& ctx, uint32_t target);

// grain.cpp: film grain, the last LDR pass (docs/RENDERER.md "Post chain: film grain on the
// SPUs"); the maths is grain.h's. The LDR image at local offset `source` with its grain into
// `target` (both W × H A8R8G8B8, pitch W · 4), for the frame whose key is grain::frameKey(seed,
// frame).
//   On the RSX: kFpGrain on a full-screen triangle.
Status writeGrainRsx(alloc::SubListWriter& w, const PassContext& ctx, uint32_t source, uint32_t target, uint32_t key);
//   On the SPUs, the RSX's half: NV3089 copy of `source` into the main-memory image
//   (FrameResources::grainHost), back-end label kGrainCopied = ticket, SEMAPHORE_ACQUIRE on
//   kGrainDone = ticket, NV3089 copy of the main-memory image into `target`.
Status writeGrainSpu(alloc::SubListWriter& w, const PassContext& ctx, uint32_t source, uint32_t target, uint32_t ticket);
//   The SPUs' half: one frame's handoff, shared by its tile jobs (they outlive no frame).
struct GrainHandoff {
    uint8_t* host = nullptr;  // the main-memory image
    uint32_t pitch = 0, width = 0, height = 0, rowsPerTile = 0, tiles = 0;
    uint32_t key = 0, strength = 0, ticket = 0;
    gpu::Rsx* rsx = nullptr;  // its labels; a fault ends the wait
    uint32_t watchdogMs = 20000;
    TraceRecorder* trace = nullptr;
    std::vector<jobs::JobDesc> tileJobs;  // the tiles, started by the gate job once the copy is there
    std::atomic<uint32_t> remaining{0};
    std::atomic<uint64_t> spuNs{0}, waitNs{0}, dmaBytes{0};
};
// Rows per tile job for a row of `pitch` bytes: a power of two, at most 32, whose rows fit in
// 128 KiB of local store.
uint32_t grainRowsPerTile(uint32_t pitch);
// Sets `h` up for this frame (remaining = tiles) and returns the handoff's SPU jobs for the runner's
// `afterLists`: one gate job that waits for the RSX's copy, then runs the tile jobs (strict mode)
// as a job list on every SPU, helping with them itself.
std::vector<jobs::JobDesc> grainTileJobs(GrainHandoff& h);

}  // namespace cf::render
