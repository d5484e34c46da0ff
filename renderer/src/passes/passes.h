// The frame's passes (docs/RENDERER.md "The passes"): each writes display-list jobs for the SPUs,
// one file per pass. A pass gets what it reads explicitly: the scene, the options and the frame's
// GPU resources (PassContext, all read-only and shared by every job of the frame), the frame's
// view, and the sub-list writer of its job.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "allocator/allocator.h"
#include "cmdbuf/gcm.h"
#include "common/error.h"
#include "display/labels.h"
#include "gpu_emu/rsx.h"
#include "jobs/job.h"
#include "renderer/frame.h"
#include "renderer/scene.h"

#include "frame_resources.h"
#include "frame_view.h"
#include "programs.h"
#include "sun_cascades.h"

namespace cf::render {

// A back-end label written at the end of each pass, its value the pass's index in the frame graph
// (frame_graph.h appends it): the RSX's own record of when a pass ended (the observer turns it
// into per-pass times and counters). The label map owns its number.
inline constexpr uint32_t kPassLabel = display::labels::kPassEnd;

// Light i's occlusion query lands in report entry kFirstLightReport + i (local report area).
// The report area's top quarter belongs to the coronas (corona j's query in kFirstCoronaReport +
// j), so the lights stop below it: at most 1520 lights, 512 coronas.
inline constexpr uint32_t kFirstLightReport = 16;
inline constexpr uint32_t kFirstCoronaReport = 1536;
inline constexpr uint32_t kMaxLights = kFirstCoronaReport - kFirstLightReport;
inline constexpr uint32_t kMaxCoronas = gpu::kReportCount - kFirstCoronaReport;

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

// transparent.cpp: the forward pass's transparent objects (Scene::transparent), drawn by one job.
bool hasTransparent(const Scene& scene);
// An uber-light: a light's index, or kSun; its score (its radiance at the object's bounds).
struct UberLight {
    static constexpr uint32_t kSun = 0xFFFFFFFFu;
    float score = 0;
    uint32_t index = 0;
};
// The (up to kMaxUberLights) most influential lights on an object with world bounds `b`: the
// point, spot and Frankenstein lights in range of the bounds and the sun, strongest first.
std::vector<UberLight> chooseUberLights(const PassContext& ctx, const Bounds& b, const SunPlan& sun);
struct TransparentCounts {
    uint64_t objects = 0, uberLights = 0;  // written by the pass's job
};
Status writeTransparent(alloc::SubListWriter& w, const PassContext& ctx, const FrameView& fv, const SunPlan& sun, double t,
                        TransparentCounts& counts);


// particles.cpp: the forward pass's particles (docs/RENDERER.md "Forward pass: particles and
// coronas"). The emitters in view, furthest first (the PPU's order of their jobs).
std::vector<uint32_t> particleEmitterOrder(const PassContext& ctx, const FrameView& fv);
struct ParticleCounts {
    std::atomic<uint64_t> simulated{0}, drawn{0}, vertexBytes{0};
};
// Emitter `index`'s job: simulates its particles at `t`, lights them per vertex (ambient from the
// probe grid, the sun, its nearest lights), sorts them back to front and draws them as quads
// whose vertices are embedded in the chunk of the draw that reads them.
Status writeParticles(alloc::SubListWriter& w, const PassContext& ctx, uint32_t index, const FrameView& fv, double t,
                      ParticleCounts& counts);
// Half resolution (RenderOptions::particlesHalfRes): the half-size view depth from the G-buffer's
// depth, the half-size target's clear (the particle jobs then draw into it), and the depth-aware
// upsample of the half-size particles into RT0.
inline uint32_t halfSize(uint32_t n) { return (n + 1) / 2; }
// The state the forward pass's camera-facing quads (particles, coronas) are drawn with: depth
// LEQUAL without writes, no stencil, depth bounds or culling, every channel, `blend`, the quad
// vertex program (kVpParticle) with `clipRows` (4 rows to clip space) and its vertex arrays.
bool forwardQuadState(cmdbuf::CommandWriter& c, const cmdbuf::gcm::BlendDesc& blend, std::span<const float> clipRows);
Status writeParticleDepth(alloc::SubListWriter& w, const PassContext& ctx, const FrameView& fv);
Status writeParticleClear(alloc::SubListWriter& w, const PassContext& ctx);
Status writeParticleComposite(alloc::SubListWriter& w, const PassContext& ctx, const FrameView& fv);

// coronas.cpp: the coronas. Corona j is light `lights[j]` (the lights with Light::corona).
// Per frame, each corona's visibility fades towards the visible fraction its query measured in
// the previous frame: fade += kCoronaFade · (visible − fade), so a step from hidden to fully
// visible (or back) is within 5 % of its end after kCoronaFadeFrames frames
// ((1 − 0.35)^7 = 0.049).
inline constexpr float kCoronaFade = 0.35f;
inline constexpr uint32_t kCoronaFadeFrames = 7;
struct CoronaWork {
    std::vector<uint32_t> lights;   // per corona, its light
    std::vector<float> fade;        // per corona: this frame's intensity (from the frames before)
    std::vector<float> visible;     // per corona: the previous frame's visible fraction
    std::vector<uint32_t> samples;  // per corona, written by its job: the query quad's samples (0 = no query)
};
// The coronas' job: per corona in view, an occlusion query over a small window-aligned quad at
// the light (depth test, no colour: the null program) into its report, then its flare added into
// RT0 under conditional rendering on that query, at `fade`'s intensity.
Status writeCoronas(alloc::SubListWriter& w, const PassContext& ctx, const FrameView& fv, CoronaWork& work);

// resolve.cpp: RT0's samples into the HDR surface at `target` (the frame graph's), where the post
// chain starts.
Status writeResolve(alloc::SubListWriter& w, const PassContext& ctx, uint32_t target);

// The post chain after the HDR effects (docs/RENDERER.md "Post chain: exposure, tone map, grading,
// vignette"); each takes the local offsets of the surfaces it reads and writes.
inline constexpr uint32_t kNoSurface = ~0u;
// A post surface drawn to: one sample per pixel, RGBA16F (`half`) or A8R8G8B8.
struct PostTarget {
    uint32_t offset = 0, width = 0, height = 0;
    bool half = false;
};
// exposure.cpp. The log-luminance chain's levels (width, height), the first W/4 × H/4 (rounded
// up), each next a quarter of the last across and down, the last 1 × 1.
std::vector<std::pair<uint32_t, uint32_t>> luminanceChain(uint32_t width, uint32_t height);
struct ExposureTargets {
    uint32_t hdr = 0;
    std::vector<PostTarget> chain;  // luminanceChain's levels
    uint32_t adapted = 0;           // the persistent 1 × 1 adapted luminance
};
// `adaptation`: this frame's blend weight 1 − exp(−rate · dt); `history`: the adapted surface
// holds an earlier frame's value (else this frame's is taken as it is).
Status writeExposure(alloc::SubListWriter& w, const PassContext& ctx, const ExposureTargets& targets, float adaptation, bool history);
// tone_map.cpp. `adapted` = kNoSurface: the fixed exposure (RenderOptions::autoExposure off).
Status writeToneMap(alloc::SubListWriter& w, const PassContext& ctx, uint32_t hdr, uint32_t adapted, uint32_t ldr);
// grade.cpp: the LUT (FrameResources::lut), the vignette.
Status writeGrade(alloc::SubListWriter& w, const PassContext& ctx, uint32_t in, uint32_t out);
Status writeVignette(alloc::SubListWriter& w, const PassContext& ctx, uint32_t in, uint32_t out);

// post_fx.cpp: the HDR post chain's draws (docs/RENDERER.md "Post chain"), each a full-screen
// triangle into one RGBA16F image; the images are the frame graph's, given by place and size.
struct PostImage {
    uint32_t offset = 0, width = 0, height = 0;
};
// Motion blur: RT2 → tile maxima → their neighbourhood maxima → the gather from `source` into `out`.
struct MotionBlurImages {
    PostImage source, tileMax, neighbourMax, out;
};
Status writeMotionTileMax(alloc::SubListWriter& w, const PassContext& ctx, const MotionBlurImages& im);
Status writeMotionNeighbourMax(alloc::SubListWriter& w, const PassContext& ctx, const MotionBlurImages& im);
Status writeMotionBlur(alloc::SubListWriter& w, const PassContext& ctx, const MotionBlurImages& im, const FrameView& fv);
// Depth of field: `source` → `half` (colour, CoC) → `blurred` → the composite into `out`.
struct DofImages {
    PostImage source, half, blurred, out;
};
Status writeDofDownsample(alloc::SubListWriter& w, const PassContext& ctx, const DofImages& im, const FrameView& fv);
Status writeDofBlur(alloc::SubListWriter& w, const PassContext& ctx, const DofImages& im);
Status writeDofComposite(alloc::SubListWriter& w, const PassContext& ctx, const DofImages& im, const FrameView& fv);
// Bloom: the bright pass from `source` into level[0] (1/2), each level the next's source (down to
// 1/16), each but the first blurred (across into temp[i], down back into level[i]), then summed upwards
// (temp[i] = level[i] + temp[i + 1] upsampled; the smallest level is its own sum) and added to
// `source` into `out`.
struct BloomImages {
    PostImage source;
    std::array<PostImage, kBloomLevels> level, temp;
    PostImage out;
};
Status writeBloomBright(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im);
Status writeBloomDown(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im, uint32_t level);  // level − 1 → level
Status writeBloomBlur(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im, uint32_t level, bool across);
Status writeBloomUp(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im, uint32_t level);  // level < kBloomLevels − 1
Status writeBloomComposite(alloc::SubListWriter& w, const PassContext& ctx, const BloomImages& im);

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
