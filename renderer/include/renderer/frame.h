// The Killzone 2 frame on the emulated RSX (docs/RENDERER.md): every pass is a set of
// display-list jobs that SPU threads write into the allocator's blocks, out of order, behind the
// slots of the PPU's main list; every GPU effect goes through commands.
//
// The passes, a linear pass graph (renderer/src/frame_graph.h): setup (surfaces, clears) →
// geometry (the G-buffer, split into several jobs that cull and draw their share of the objects)
// → sky → lights (stencil volumes, depth bounds, queries, shadow maps) → sun (occlusion mask,
// stable cascaded shadow maps) → transparent, particles, coronas (the forward pass) → resolve
// (RGBA16F HDR) → the HDR post passes (motion blur, depth of field, bloom) → exposure (log-average
// luminance, temporal adaptation) → tone map (Reinhard's operator with a white point) → grading
// (3D LUT) → vignette → film grain (on the RSX, or on the SPUs behind a semaphore handshake).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "allocator/allocator.h"
#include "display/runner.h"
#include "common/error.h"
#include "common/trace.h"
#include "gpu_emu/counters.h"
#include "renderer/scene.h"

namespace cf::render {

// The smallest command block the frame can be written into (RenderOptions::blockBytes).
inline constexpr uint32_t kMinBlockBytes = 4096;

struct RenderOptions {
    uint32_t width = 1280, height = 720;
    uint32_t msaa = 2;                 // 1, 2 (diagonal) or 4 (square)
    int spus = 6;                      // 1..6
    alloc::StrategyKind allocator = alloc::StrategyKind::kFencedBlocks;
    uint32_t blockBytes = 4 << 10;     // fenced blocks (Killzone 2's allocator)
    uint32_t blockCount = 184;         // user labels 72 … 255, one fence each
    uint32_t geometryJobs = 12;        // the G-buffer pass split into this many jobs
    uint32_t rasterThreads = 0;        // the RSX's tile threads; 0 = one per host core
    // The post chain after the HDR effects (docs/RENDERER.md "Post chain: exposure, tone map,
    // grading, vignette"). Exposure: the log-average luminance L̄ of the HDR image with temporal
    // adaptation (`adaptationRate` per second: the adapted value moves 1 − exp(−rate · dt) of the
    // way to this frame's each frame), the pixel scaled by exposureKey / L̄; off: by the fixed
    // `exposure`. The tone map's white point: the scaled luminance mapped to white.
    bool autoExposure = true;
    float exposure = 1.0f;
    float exposureKey = 0.18f;
    float adaptationRate = 1.5f;
    float whitePoint = 4.0f;
    // Colour grading through a 3D LUT: `lutPath` a .cube file (renderer/color_lut.h), empty =
    // the neutral table. The vignette: radial darkening by up to `vignetteStrength` (0 … 1).
    bool grading = true;
    std::string lutPath;
    bool vignette = true;
    float vignetteStrength = 0.35f;
    // Film grain, the last LDR pass (docs/RENDERER.md "Post chain: film grain on the SPUs"):
    // seeded noise from (seed, frame, pixel), luminance-dependent, `grainStrength` 0 … 1. Where it
    // runs: a fragment program on the RSX, or strict-mode SPU jobs on a main-memory copy of the
    // image behind a semaphore handshake. Both give the same bits.
    bool grain = true;
    uint32_t grainSeed = 1;
    float grainStrength = 0.08f;
    enum class GrainOn : uint8_t { kRsx, kSpu } grainOn = GrainOn::kSpu;
    bool quincunx = true;              // 2× MSAA: the tone map resolves with the quincunx filter (else box)
    double frameSeconds = 1.0 / 30.0;  // scene time between frames (motion vectors)
    // The light passes (docs/RENDERER.md "Lights"). `reference`: every light as a brute-force
    // full-screen pass (no stencil, depth bounds or queries), and the sun's cascades each as one
    // on every pixel (no mask, no depth bounds, no caster culling, every sample all of its
    // cascade's PCF taps, full MSAA). The switches turn single optimisations off; none of them
    // may change the image.
    bool lights = true;
    bool reference = false;
    bool lightStencil = true;       // mark the volume in stencil (back faces GEQUAL) before shading
    bool lightDepthBounds = true;   // depth bounds = the volume's z range
    bool lightQueries = true;       // occlusion query on a null-program pass, conditional shading
    bool shadows = true;            // shadow maps for shadow-casting spot and Frankenstein lights
    float smallLightFraction = 0.2f;  // below this angular size (of the diagonal FOV): no stencil pass
    // The sun (docs/RENDERER.md "The sun"): a sun-occlusion stencil mask, then per cascade its
    // shadow map and a full-screen pass under depth bounds = the cascade's depth range. The
    // switches below `sunCascades` turn single optimisations off.
    bool sun = true;
    uint32_t sunCascades = 4;          // 1 … 4; the furthest is unshadowed
    float sunDistance = 60.0f;         // the cascades split [znear, sunDistance]; the last reaches to infinity
    float sunLambda = 0.75f;           // the practical split's blend (1 = logarithmic)
    bool sunStable = true;             // stable cascades (sphere fit, world-fixed axes, texel snapping)
    bool sunMask = true;               // the sun-occlusion stencil mask
    bool sunDepthBounds = true;        // each cascade's pass under depth bounds = its range
    bool sunCasterCulling = true;
    enum class SunMsaa : uint8_t { kPerCascade, kFull, kReduced } sunMsaa = SunMsaa::kPerCascade;
    bool sunMapsReadBack = false;      // keep the cascades' maps to the end of the frame (their hashes in the stats)
    // The cascades' passes also write each pixel's sample-0 sun visibility (real-time shadow ×
    // baked occlusion) to a second target, read back as the G-buffer channel sun.shadow.
    bool sunShadowLayer = false;
    bool lightning = false;            // play the scene's lightning flashes (Sun::flashes) over the frames
    // The forward pass (docs/RENDERER.md "Forward pass: transparency"): the transparent objects
    // (Material::blend) sorted back to front on the SPU and blended into RT0, each lit by its
    // uber-lights. Off: they are not drawn at all.
    bool transparent = true;
    // The forward pass (docs/RENDERER.md "Forward pass: particles and coronas"): the scene's
    // particle emitters, and the coronas of the lights that have one.
    bool particles = true;
    bool coronas = true;
    // The particles into a half-size target over a half-size depth (the nearest of each 2 × 2
    // pixels' samples), composited into RT0 with a depth-aware upsample.
    bool particlesHalfRes = false;
    // The HDR post chain between the resolve and the tone map (docs/RENDERER.md "Post chain"),
    // each pass its own switch. Motion blur: along RT2's motion (sample 0), the blur `motionBlurScale`
    // (the shutter's fraction of the frame) of the motion, at most `motionBlurMax` pixels long.
    bool motionBlur = true;
    float motionBlurScale = 0.5f;
    float motionBlurMax = 24.0f;
    // Depth of field: the circle of confusion (radius, pixels) of a pixel at view depth z is, with
    // s = aperture · (height / 720), s · (1 − focusDistance / z) behind the focus (→ s at infinity,
    // the far blur) and s · (z − focusDistance) / focusDistance in front of it (→ −s at the camera,
    // the near blur).
    bool dof = true;
    float focusDistance = 6.0f;        // metres (view depth)
    float aperture = 3.0f;             // pixels at 720 lines: the far field's circle of confusion
    // Bloom: the radiance above `bloomThreshold` (luminance) blurred over a chain of 1/2 … 1/16
    // images and added back, scaled by `bloomIntensity`.
    bool bloom = true;
    float bloomThreshold = 2.0f;
    float bloomIntensity = 0.15f;
    // The reuse checker on the frame's own display lists (docs/ALLOCATOR.md "The checker"): every
    // claim, fetch and back-end read is checked and claimed memory is poisoned; a violation makes
    // render() fail with kCheckFailed. `inject` plants one of the allocator's deliberate bugs
    // (fenced blocks only) so the checker can be shown to catch it.
    bool checkReuse = false;
    alloc::Injection inject = alloc::Injection::kNone;
    uint32_t injectEvery = 4;
    display::TimingNoise noise;        // random SPU and RSX delays (stress runs); never changes the image
    uint32_t watchdogMs = 20000;
    bool zcull = true;                 // the RSX's ZCULL (coarse per-block rejection); never changes the image
    TraceRecorder* trace = nullptr;
};

// One pass of a frame, as the RSX executed it.
struct PassStats {
    std::string name;
    double hostMs = 0;       // RSX back-end wall time from the end of the previous pass
    double estRsxMs = 0;     // the timing model's estimate
    // counters.inc, Pass column: the sums of the pass's DrawCounters, and its draws.
#define CF_COUNTER_STRUCT PassStats
#define CF_COUNTER_SELECT(Draw, Observed, Rsx, Pass) CF_COUNTER_IF_##Pass
#include "gpu_emu/counter_struct.inc"
};

struct LightStats {
    uint64_t total = 0;            // lights in the scene
    uint64_t culled = 0;           // outside the view frustum (their jobs write nothing)
    uint64_t skippedByQuery = 0;   // their occlusion query counted no sample: shading skipped by the RSX
    uint64_t stencil = 0;          // stencil mark + shade
    uint64_t depthBoundsOnly = 0;  // small on screen: front faces with depth bounds, no stencil
    uint64_t inside = 0;           // the camera inside the volume: one pass, back faces, no stencil
    uint64_t fullScreen = 0;       // reference mode: brute-force full-screen passes
    uint64_t shadowed = 0;         // shadowed program and a shadow map (spot and Frankenstein lights)
    uint64_t shadowCasters = 0;    // objects drawn into shadow maps (after caster culling)
};

// The forward pass's transparent objects.
struct TransparentStats {
    uint64_t objects = 0;      // visible transparent objects drawn
    uint64_t uberLights = 0;   // the lights chosen for them, summed over the objects (the sun counts)
};

struct FrameStats {
    LightStats lights;
    TransparentStats transparent;
    uint64_t frame = 0;
    std::vector<PassStats> passes;
    double hostMs = 0;          // kick to RSX idle
    double estRsxMs = 0;
    double starvationMs = 0;    // RSX spinning on unpatched slots
    double spuStallMs = 0;      // SPU jobs waiting for command memory
    double ppuWaitMs = 0;       // the PPU holding jobs back until the RSX consumed earlier lists
    uint64_t fragmentsShaded = 0;
    uint64_t commandBytes = 0, dataBytes = 0, chunks = 0, blocksUsed = 0;
    uint64_t allocClaims = 0, allocReuses = 0;  // the allocator's claims and reuses over the run so far
    size_t peakCommandMemory = 0;
    uint64_t objects = 0, objectsVisible = 0, trianglesSubmitted = 0;
    uint64_t displayListJobs = 0;
    // The reuse checker (RenderOptions::checkReuse): claims checked, back-end reads checked and
    // violations, over the renderer's whole run so far.
    bool reuseChecked = false;
    uint64_t reuseClaimsChecked = 0, reuseReadsChecked = 0, reuseViolations = 0;
    std::string firstViolation;
    // The sun's cascades (empty without the sun).
    struct SunCascade {
        float zNear = 0, zFar = 0, texel = 0;
        uint32_t mapSize = 0, taps = 0;  // 0: unshadowed
        bool reduced = false;
        uint64_t casters = 0, culledFrustum = 0, culledReach = 0, culledSize = 0, drawn = 0;
        // From its passes ("sun cascade i map", "sun cascade i"): pixels shaded, samples rejected
        // by the depth bounds and by the mask's stencil, times (map and shading; the map's alone).
        uint64_t pixelsLit = 0, rejectedDepthBounds = 0, rejectedMask = 0;
        double hostMs = 0, estRsxMs = 0, mapHostMs = 0, mapEstRsxMs = 0;
        uint64_t mapHash = 0;            // RenderOptions::sunMapsReadBack only
    };
    std::vector<SunCascade> sunCascades;
    float sunIntensity = 0;  // this frame's, lightning included
    // The exposure pass (RenderOptions::autoExposure; 0 when off): this frame's log-average
    // luminance and the adapted value the tone map used, read back after the frame for the stats.
    float sceneLuminance = 0, adaptedLuminance = 0;
    uint64_t sunBakedObjects = 0;  // objects with the sun in their light map (Object::sunBaked)
    // The particles: emitters in view (their jobs), particles simulated and drawn (in the view
    // frustum), the bytes of vertices embedded in the frame's command memory.
    struct Particles {
        uint64_t emitters = 0, emittersInView = 0, simulated = 0, drawn = 0, vertexBytes = 0;
    } particles;
    // Per corona (RenderOptions::coronas): its light, the intensity it was drawn with (its fade),
    // and what its query measured this frame — the samples of its quad when nothing hides it
    // (0: not queried, out of view) and the fraction of them that passed (the next frame's fade
    // moves towards it).
    struct Corona {
        uint32_t light = 0;
        float fade = 0, visible = 0;
        uint32_t querySamples = 0;
    };
    std::vector<Corona> coronas;
    // The film grain's SPU half (RenderOptions::grainOn = kSpu): its tile jobs, their SPU time
    // (DMA and processing, summed over the jobs), the gate job's wait for the RSX's copy (it
    // starts once the lists are written, so most of it is the RSX rendering the frame), the bytes
    // the tiles moved by DMA.
    struct Grain {
        bool spu = false;
        uint32_t tiles = 0, rowsPerTile = 0;
        double spuMs = 0, waitMs = 0;
        uint64_t dmaBytes = 0;
    } grain;
    uint64_t imageHash = 0;     // the final LDR image
    uint64_t gbufferHash = 0;   // every G-buffer surface, all samples
};

// A frame's images, read back from the RSX's memory. Row 0 is the top.
struct FrameImages {
    uint32_t width = 0, height = 0;
    std::vector<uint8_t> ldr;  // RGBA8, tone-mapped
    std::vector<float> hdr;    // RGBA float, the resolved light accumulation (linear radiance)
    // The G-buffer (sample 0 of each pixel) as named channels (DESIGN.md EXR conventions).
    struct Channel {
        std::string name;
        std::vector<float> data;
    };
    std::vector<Channel> gbuffer;
};

struct FrameResult {
    FrameStats stats;
    FrameImages images;
};

class FrameRenderer {
public:
    // Uploads the scene (vertex, index and texture memory) and registers the programs. Fails
    // (kBadInput) when the options are out of range or the scene does not fit the RSX's memory.
    static Result<std::unique_ptr<FrameRenderer>> create(const Scene& scene, const RenderOptions& options);
    ~FrameRenderer();

    // Renders frame `frame` (scene time frame · frameSeconds) from `camera`. `readImages`: read
    // back the images (the benchmark skips it). RT2's motion vectors carry the camera's motion
    // from the previous call when that call rendered frame − 1 (docs/RENDERER.md "Motion").
    Result<FrameResult> render(uint64_t frame, const Camera& camera, bool readImages = true);

    const RenderOptions& options() const;
    // The frame's pass graph, compiled, in Graphviz's dot language (passes, surfaces, sizes).
    std::string graphDot() const;

private:
    FrameRenderer();
    class Impl;
    std::unique_ptr<Impl> m_impl;
};

// The stats as JSON text (the contract's keys; docs/RENDERER.md "Stats").
std::string frameStatsJson(const FrameStats& stats, const Scene& scene, const RenderOptions& options);

}  // namespace cf::render
