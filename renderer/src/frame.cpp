#include "renderer/frame.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "common/check.h"
#include "renderer/color_lut.h"
#include "display/labels.h"
#include "display/runner.h"
#include "frame_graph.h"
#include "frame_images.h"
#include "frame_passes.h"
#include "frame_resources.h"
#include "frame_stats.h"
#include "frame_view.h"
#include "gpu_emu/rsx.h"
#include "grain.h"
#include "passes/commands.h"
#include "programs.h"

// The frame's orchestration: the options checked, the pass graph declared and compiled (it places
// the surfaces), the resources uploaded after them, and per frame the graph's display-list jobs —
// one file per pass under passes/ writes them — run through the display runner, then the figures
// and images read back.
namespace cf::render {

using display::ListJob;

class FrameRenderer::Impl {
public:
    Impl(const Scene& s, const RenderOptions& o) : scene(s), opt(o) {}

    Status init();
    Result<FrameResult> render(uint64_t frame, const Camera& camera, bool readImages);

    const Scene& scene;
    RenderOptions opt;
    gpu::ProgramRegistry programs;
    PassObserver observer;
    // The film grain's main-memory image (FrameResources::grainHost), mapped into the RSX's IO
    // space: declared before the runner, so it outlives the RSX that maps it.
    struct FreeDeleter {
        void operator()(uint8_t* p) const { std::free(p); }
    };
    std::unique_ptr<uint8_t, FreeDeleter> grainImage;
    uint32_t grainTickets = 0;  // handoffs so far
    std::unique_ptr<display::DisplayRunner> runner;
    FrameResources res;
    const PassContext ctx{scene, opt, res};
    FrameGraph graph;
    FrameSurfaces surfaces;
    FrameWork work;  // the frame being built, read by the graph's records
    Bounds sunBounds;  // the scene's extent for the sun's cascades, fixed for the run
    std::optional<FrameView> lastView;  // the previous render()'s view: RT2's camera motion
    std::optional<uint64_t> exposureFrame;  // the frame the adapted luminance was last written in
    std::optional<uint64_t> coronaFrame;    // the frame the coronas' fades were last moved for
    std::string lastCamera;                 // the previous render()'s camera (a cut: another one)
};

Status FrameRenderer::Impl::init() {
    if (opt.width < 8 || opt.height < 8 || opt.width > 4096 || opt.height > 4096)
        return Error{"bad image size", "--size", std::to_string(opt.width) + "x" + std::to_string(opt.height) +
                                                     " is outside 8x8 … 4096x4096", ExitCode::kUsage};
    if (opt.msaa != 1 && opt.msaa != 2 && opt.msaa != 4)
        return Error{"bad MSAA mode", "--msaa", std::to_string(opt.msaa) + " is not 1, 2 or 4", ExitCode::kUsage};
    if (opt.spus < 1 || opt.spus > 6) return Error{"bad SPU count", "--spus", std::to_string(opt.spus) + " is not 1 … 6", ExitCode::kUsage};
    if (opt.geometryJobs < 1 || opt.geometryJobs > 256)
        return Error{"bad job count", "geometry jobs", std::to_string(opt.geometryJobs) + " is not 1 … 256", ExitCode::kUsage};
    if (opt.allocator == alloc::StrategyKind::kFencedBlocks && (opt.blockCount < 2 || opt.blockCount > display::labels::kMaxBlocks))
        return Error{"bad block count", "--blocks", std::to_string(opt.blockCount) + " is not 2 … " + std::to_string(display::labels::kMaxBlocks),
                     ExitCode::kUsage};
    // A block must hold the frame's largest command group: a light's program descriptors with the
    // volume passes that read them (measured per light, passes/lights.cpp: under 3 KiB).
    if (opt.blockBytes < kMinBlockBytes || opt.blockBytes > (1u << 20) || opt.blockBytes % 16 != 0)
        return Error{"bad block size", "--block-size",
                     std::to_string(opt.blockBytes) + " is not a multiple of 16 in " + std::to_string(kMinBlockBytes) +
                         " … 1048576 bytes (a block must hold a light's descriptors and volume passes)",
                     ExitCode::kUsage};
    if (opt.sunCascades < 1 || opt.sunCascades > kMaxSunCascades)
        return Error{"bad cascade count", "--sun-cascades", std::to_string(opt.sunCascades) + " is not 1 … 4", ExitCode::kUsage};
    if (!(opt.sunDistance > 0.0f) || !(opt.sunDistance <= 1e6f) || !(opt.sunLambda >= 0.0f) || !(opt.sunLambda <= 1.0f))
        return Error{"bad sun cascades", "--sun-distance", "the distance must be in (0, 1e6] and the split's λ in [0, 1]", ExitCode::kUsage};
    // The post chain's parameters (docs/RENDERER.md "Post chain"); NaN fails every range.
    if (!(opt.motionBlurScale >= 0.0f && opt.motionBlurScale <= 4.0f))
        return Error{"bad motion blur scale", "--motion-blur-scale", std::to_string(opt.motionBlurScale) + " is not in 0 … 4", ExitCode::kUsage};
    if (!(opt.motionBlurMax >= 0.0f && opt.motionBlurMax <= 64.0f))
        return Error{"bad motion blur length", "--motion-blur-max", std::to_string(opt.motionBlurMax) + " is not in 0 … 64 pixels",
                     ExitCode::kUsage};
    if (!(opt.focusDistance > 0.0f && opt.focusDistance <= 1e5f))
        return Error{"bad focus distance", "--focus-distance", std::to_string(opt.focusDistance) + " is not in (0, 1e5] metres", ExitCode::kUsage};
    if (!(opt.aperture >= 0.0f && opt.aperture <= 32.0f))
        return Error{"bad aperture", "--aperture", std::to_string(opt.aperture) + " is not in 0 … 32 pixels", ExitCode::kUsage};
    if (!(opt.bloomThreshold >= 0.0f && opt.bloomThreshold <= 65504.0f))
        return Error{"bad bloom threshold", "--bloom-threshold", std::to_string(opt.bloomThreshold) + " is not in 0 … 65504", ExitCode::kUsage};
    if (!(opt.bloomIntensity >= 0.0f && opt.bloomIntensity <= 16.0f))
        return Error{"bad bloom intensity", "--bloom-intensity", std::to_string(opt.bloomIntensity) + " is not in 0 … 16", ExitCode::kUsage};
    if (opt.inject != alloc::Injection::kNone && opt.allocator != alloc::StrategyKind::kFencedBlocks)
        return Error{"bad option", "--inject", "the injections are bugs of the fenced blocks: use --allocator blocks", ExitCode::kUsage};
    auto finite = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
    if (!finite(opt.exposure, 1e-6f, 1e6f) || opt.exposure <= 0.0f)
        return Error{"bad exposure", "--exposure", std::to_string(opt.exposure) + " is not a positive number (at most 1e6)", ExitCode::kUsage};
    if (!finite(opt.exposureKey, 1e-4f, 10.0f))
        return Error{"bad exposure key", "--exposure-key", std::to_string(opt.exposureKey) + " is not in 0.0001 … 10", ExitCode::kUsage};
    if (!finite(opt.adaptationRate, 0.0f, 1000.0f))
        return Error{"bad adaptation rate", "--adaptation-rate", std::to_string(opt.adaptationRate) + " is not in 0 … 1000 per second",
                     ExitCode::kUsage};
    if (!finite(opt.whitePoint, 1e-3f, 1e4f))
        return Error{"bad white point", "--white-point", std::to_string(opt.whitePoint) + " is not in 0.001 … 10000", ExitCode::kUsage};
    if (!finite(opt.vignetteStrength, 0.0f, 1.0f))
        return Error{"bad vignette strength", "--vignette-strength", std::to_string(opt.vignetteStrength) + " is not in 0 … 1", ExitCode::kUsage};
    ColorLut lut;
    if (opt.grading) {
        if (opt.lutPath.empty()) {
            lut = neutralLut();
        } else {
            auto loaded = loadCubeLut(opt.lutPath);
            if (!loaded) return loaded.error();
            lut = std::move(*loaded);
        }
    }
    if (!std::isfinite(opt.grainStrength) || opt.grainStrength < 0.0f || opt.grainStrength > 1.0f)
        return Error{"bad grain strength", "--grain-strength", std::to_string(opt.grainStrength) + " is not in 0 … 1", ExitCode::kUsage};
    registerPrograms(programs);

    if (scene.lights.size() > kMaxLights)
        return Error{"too many lights", scene.source, std::to_string(scene.lights.size()) + " lights (at most " + std::to_string(kMaxLights) + ")"};

    if (opt.coronas) {
        for (uint32_t i = 0; i < scene.lights.size(); ++i)
            if (scene.lights[i].corona) work.coronas.lights.push_back(i);
        if (work.coronas.lights.size() > kMaxCoronas)
            return Error{"too many coronas", scene.source,
                         std::to_string(work.coronas.lights.size()) + " lights with a corona (at most " + std::to_string(kMaxCoronas) + ")"};
        work.coronas.fade.assign(work.coronas.lights.size(), 0.0f);
        work.coronas.visible.assign(work.coronas.lights.size(), 0.0f);
        work.coronas.samples.assign(work.coronas.lights.size(), 0u);
    }

    // Local memory: the graph's surfaces from offset 0 (the G-buffer super-sampled, the shadow
    // maps, the post targets), then the scene.
    if (sunEnabled(scene, opt)) sunBounds = sunSceneBounds(scene);
    surfaces = declareFramePasses(graph, ctx, work);
    if (Status s = graph.compile(0, 4096); !s) return s;
    const Layout layout = layoutFromGraph(graph, surfaces, opt);
    const uint64_t lutBytes = uint64_t{lut.size} * lut.size * lut.size * 8;
    const uint64_t need = localMemoryNeed(layout, scene) + lutBytes + 4096;
    const size_t localBytes = std::max<size_t>(size_t{64} << 20, (need + (size_t{16} << 20)) & ~((size_t{1} << 20) - 1));
    if (localBytes > (size_t{1} << 30))
        return Error{"the scene does not fit the RSX's memory", scene.source,
                     std::to_string(need >> 20) + " MiB of surfaces, textures and geometry (at most 1 GiB)"};

    display::RunnerConfig dc;
    dc.spus = opt.spus;
    dc.alloc.kind = opt.allocator;
    dc.alloc.blockBytes = opt.blockBytes;
    dc.alloc.blockCount = opt.blockCount;
    dc.alloc.poison = opt.checkReuse;
    dc.alloc.inject = opt.inject;
    dc.alloc.injectEvery = opt.injectEvery;
    dc.checkReuse = opt.checkReuse;
    dc.noise = opt.noise;
    dc.localMemoryBytes = localBytes;
    dc.rasterThreads = opt.rasterThreads;
    dc.watchdogMs = opt.watchdogMs;
    dc.zcull = opt.zcull;
    dc.programs = &programs;
    dc.observer = &observer;
    dc.trace = opt.trace;
    runner = std::make_unique<display::DisplayRunner>(dc);
    observer.attach(&runner->rsx());
    res = uploadResources(runner->rsx().memory(), scene, layout, localBytes);
    if (opt.grading) {
        // The LUT as a 2D strip of FP16 texels (N² × N: slice b at x = b · N), uploaded once.
        const uint32_t n = lut.size;
        std::vector<uint16_t> strip(size_t{n} * n * n * 4);
        for (uint32_t b = 0; b < n; ++b)
            for (uint32_t g = 0; g < n; ++g)
                for (uint32_t r = 0; r < n; ++r) {
                    const float* e = lut.at(r, g, b);
                    uint16_t* t = &strip[(size_t{g} * n * n + size_t{b} * n + r) * 4];
                    for (int c = 0; c < 3; ++c) t[c] = floatToHalf(e[c]);
                    t[3] = floatToHalf(1.0f);
                }
        res.lut.offset = (res.uploadEnd + 4095u) & ~4095u;
        res.lut.size = n;
        for (int c = 0; c < 3; ++c) {
            res.lut.domainMin[c] = lut.domainMin[static_cast<size_t>(c)];
            res.lut.invRange[c] = 1.0f / (lut.domainMax[static_cast<size_t>(c)] - lut.domainMin[static_cast<size_t>(c)]);
        }
        CHECK_LE(uint64_t{res.lut.offset} + strip.size() * 2, localBytes);
        CHECK(runner->rsx().memory().writeLocal(res.lut.offset, std::as_bytes(std::span(strip))));
    }
    res.shadowMaps.assign(scene.lights.size(), 0);
    for (uint32_t i = 0, k = 0; i < scene.lights.size(); ++i)
        if (shadowCandidate(scene, opt, i)) res.shadowMaps[i] = graph.offset(surfaces.shadowMaps[k++]);
    for (SurfaceId m : surfaces.sunMaps) res.sunMaps.push_back(graph.offset(m));
    if (opt.grain && opt.grainOn == RenderOptions::GrainOn::kSpu) {
        // The SPUs' image: rows of a 128-byte multiple (every row a whole number of quadwords at a
        // DMA-aligned address), mapped in whole IO pages above the runner's own mappings.
        const uint32_t pitch = (opt.width * 4 + 127) & ~127u;
        const size_t bytes = (size_t{pitch} * opt.height + gpu::kIoPageSize - 1) & ~size_t{gpu::kIoPageSize - 1};
        grainImage.reset(static_cast<uint8_t*>(std::aligned_alloc(4096, bytes)));
        CHECK(grainImage);
        std::memset(grainImage.get(), 0, bytes);
        if (Status s = runner->rsx().memory().mapMainMemory(display::kCallerIo, grainImage.get(), bytes); !s) return s;
        res.grainHost = grainImage.get();
        res.grainIo = display::kCallerIo;
        res.grainPitch = pitch;
        GrainHandoff& h = work.grain;
        h.host = res.grainHost;
        h.pitch = pitch;
        h.width = opt.width;
        h.height = opt.height;
        h.rowsPerTile = grainRowsPerTile(pitch);
        h.tiles = (opt.height + h.rowsPerTile - 1) / h.rowsPerTile;
        h.strength = grain::strengthSteps(opt.grainStrength);
        h.rsx = &runner->rsx();
        h.watchdogMs = opt.watchdogMs;
        h.trace = opt.trace;
    }
    return {};
}

Result<FrameResult> FrameRenderer::Impl::render(uint64_t frame, const Camera& camera, bool wantImages) {
    FrameResult result;
    FrameStats& st = result.stats;
    st.frame = frame;
    const double t = static_cast<double>(frame) * opt.frameSeconds;
    const double tPrev = t - opt.frameSeconds;
    // A cut (another camera than the last frame's, by name) has no camera history: its motion
    // vectors would be the jump between the two views, and motion blur would smear the cut.
    const bool cut = lastCamera != camera.name;
    const FrameView fv = FrameView::from(camera, opt.width, opt.height, frame, lastView && !cut ? &*lastView : nullptr);
    lastView = fv;
    lastCamera = camera.name;

    const size_t lightCount = opt.lights ? scene.lights.size() : 0;
    work.reset(fv, t, tPrev, splitGeometry(ctx, fv, t), lightCount);
    work.sun = planSun(ctx, camera, fv, t, sunBounds);
    // The exposure's adaptation: the adapted luminance moves 1 − exp(−rate · dt) of the way to
    // this frame's value, dt the scene time since the frame that last wrote it; the first frame
    // (or one that goes back in time) has no history and takes its own value.
    work.adaptationHistory = exposureFrame && frame > *exposureFrame;
    work.adaptation = work.adaptationHistory
                          ? static_cast<float>(1.0 - std::exp(-static_cast<double>(opt.adaptationRate) *
                                                              static_cast<double>(frame - *exposureFrame) * opt.frameSeconds))
                          : 1.0f;
    if (opt.autoExposure) exposureFrame = frame;
    work.emitters = particleEmitterOrder(ctx, fv);
    // The coronas' fades move towards what the last frame's queries measured (read after that
    // frame), one step per frame since it: a function of the frames rendered before only. As for
    // the adaptation, the renderer's first frame (or one that is not after the last) has no
    // history: its fades are 1 — each flare at its light's full intensity, and its query's
    // conditional rendering still draws nothing for a light hidden in that frame.
    const bool coronaHistory = coronaFrame && frame > *coronaFrame;
    for (size_t j = 0; j < work.coronas.fade.size(); ++j) {
        if (!coronaHistory) {
            work.coronas.fade[j] = 1.0f;
            continue;
        }
        const uint64_t steps = std::min<uint64_t>(frame - *coronaFrame, 64);  // (0.65)^64: settled
        for (uint64_t k = 0; k < steps; ++k) work.coronas.fade[j] += kCoronaFade * (work.coronas.visible[j] - work.coronas.fade[j]);
    }
    coronaFrame = frame;
    work.grainKey = grain::frameKey(opt.grainSeed, frame);
    const std::vector<ListJob> jobs = graph.jobs();
    std::vector<jobs::JobDesc> grainJobs;
    if (opt.grain && opt.grainOn == RenderOptions::GrainOn::kSpu) {
        work.grain.key = work.grainKey;
        work.grain.ticket = ++grainTickets;
        grainJobs = grainTileJobs(work.grain);
    }

    observer.begin(graph.passNames());
    const gpu::RsxCounters c0 = runner->rsx().counters();
    auto r = runner->runFrame(jobs, grainJobs);
    // A failed frame leaves no history: the adapted luminance, the coronas' queries and the view
    // it would have handed on were not (all) written, so the next frame starts afresh.
    auto forgetHistory = [&] {
        lastView.reset();
        exposureFrame.reset();
        coronaFrame.reset();
    };
    // A violation comes first: a fault or a wrong list after it is its consequence (poisoned
    // memory faults the RSX when it is executed or read as a program).
    if (const display::ReuseReport rr = runner->reuseReport(); rr.violations > 0) {
        forgetHistory();
        return Error{"the reuse checker found " + std::to_string(rr.violations) + " violation(s)", "frame " + std::to_string(frame),
                     rr.first.front().describe(), ExitCode::kCheckFailed};
    }
    if (!r) {
        forgetHistory();
        return r.error();
    }
    const gpu::RsxCounters rsxDelta = runner->rsx().counters() - c0;
    st.passes = observer.passes();
    st.hostMs = r->seconds * 1e3;
    st.estRsxMs = static_cast<double>(rsxDelta.gpuCycles) / gpu::Rsx::kClockHz * 1e3;
    st.starvationMs = static_cast<double>(r->starvationNs) / 1e6;
    st.spuStallMs = static_cast<double>(r->stallNs) / 1e6;
    st.ppuWaitMs = static_cast<double>(r->ppuWaitNs) / 1e6;
    st.fragmentsShaded = rsxDelta.fragmentsShaded;
    st.commandBytes = r->commandBytes;
    st.dataBytes = r->dataBytes;
    st.chunks = r->chunks;
    st.blocksUsed = r->blocksUsed;
    st.peakCommandMemory = runner->peakCommandMemory();
    {
        const alloc::AllocatorStats as = runner->allocator().stats();
        st.allocClaims = as.claims;
        st.allocReuses = as.reuses;
    }
    if (const display::ReuseReport rr = runner->reuseReport(); rr.enabled) {
        st.reuseChecked = true;
        st.reuseClaimsChecked = rr.claimsChecked;
        st.reuseReadsChecked = rr.readsChecked;
        st.reuseViolations = rr.violations;
        if (!rr.first.empty()) st.firstViolation = rr.first.front().describe();
    }
    if (!grainJobs.empty()) {
        st.grain.spu = true;
        st.grain.tiles = work.grain.tiles;
        st.grain.rowsPerTile = work.grain.rowsPerTile;
        st.grain.spuMs = static_cast<double>(work.grain.spuNs.load()) / 1e6;
        st.grain.waitMs = static_cast<double>(work.grain.waitNs.load()) / 1e6;
        st.grain.dmaBytes = work.grain.dmaBytes.load();
    }
    st.objects = work.split.objects;
    st.objectsVisible = work.visible.load();
    st.trianglesSubmitted = work.triangles.load();
    st.displayListJobs = jobs.size();
    st.transparent.objects = work.transparent.objects;
    st.transparent.uberLights = work.transparent.uberLights;
    st.lights.total = scene.lights.size();
    for (size_t i = 0; i < lightCount; ++i) {
        switch (work.modes[i]) {
            case LightMode::kCulled: ++st.lights.culled; break;
            case LightMode::kStencil: ++st.lights.stencil; break;
            case LightMode::kDepthBoundsOnly: ++st.lights.depthBoundsOnly; break;
            case LightMode::kInside: ++st.lights.inside; break;
            case LightMode::kFullScreen: ++st.lights.fullScreen; break;
        }
        // The RSX skipped the light's shading when its query counted nothing (read after the
        // frame, for the stats only: the frame itself never reads a report back).
        if (opt.lightQueries && (work.modes[i] == LightMode::kStencil || work.modes[i] == LightMode::kDepthBoundsOnly) &&
            runner->rsx().memory().readReport((kFirstLightReport + static_cast<uint32_t>(i)) * gpu::kReportStride).value == 0)
            ++st.lights.skippedByQuery;
    }
    if (!opt.lights) st.lights.culled = st.lights.total;
    // The coronas' queries, read once the frame is done (by the next frame's fade).
    for (size_t j = 0; j < work.coronas.lights.size(); ++j) {
        const uint32_t n = work.coronas.samples[j];
        const uint32_t passed =
            n > 0 ? runner->rsx().memory().readReport((kFirstCoronaReport + static_cast<uint32_t>(j)) * gpu::kReportStride).value : 0;
        work.coronas.visible[j] = n > 0 ? std::min(1.0f, static_cast<float>(passed) / static_cast<float>(n)) : 0.0f;
        st.coronas.push_back({work.coronas.lights[j], work.coronas.fade[j], work.coronas.visible[j], n});
    }
    st.particles.emitters = opt.particles ? scene.emitters.size() : 0;
    st.particles.emittersInView = work.emitters.size();
    st.particles.simulated = work.particles.simulated.load();
    st.particles.drawn = work.particles.drawn.load();
    st.particles.vertexBytes = work.particles.vertexBytes.load();
    for (uint8_t v : work.shadowed) st.lights.shadowed += v;
    st.lights.shadowCasters = work.casters.load();
    st.sunIntensity = work.sun.intensity;
    if (work.sun.enabled)
        for (const Object& o : scene.objects) st.sunBakedObjects += o.sunBaked && !o.dynamic;
    for (uint32_t i = 0; i < work.sun.count; ++i) {
        const SunCascadePlan& cp = work.sun.cascades[i];
        const SunCasterCounts& cc = work.sunCasters[i];
        FrameStats::SunCascade sc;
        sc.zNear = work.sun.splits[i];
        sc.zFar = i + 1 == work.sun.count ? 0.0f : work.sun.splits[i + 1];  // 0: to infinity
        sc.texel = cp.shadowed ? cp.fit.texel : 0.0f;
        sc.mapSize = cp.shadowed ? cp.fit.mapSize : 0;
        sc.taps = cp.shadowed ? cp.taps : 0;
        sc.reduced = cp.reduced;
        sc.casters = cc.considered, sc.culledFrustum = cc.culledFrustum, sc.culledReach = cc.culledReach;
        sc.culledSize = cc.culledSize, sc.drawn = cc.drawn;
        // Its passes' counters: the shading pass's lit pixels and rejections, both passes' times.
        const std::string name = "sun cascade " + std::to_string(i);
        for (const PassStats& p : st.passes) {
            if (p.name == name) {
                sc.pixelsLit = p.fragmentsShaded;
                sc.rejectedDepthBounds = p.rejectedDepthBounds;
                sc.rejectedMask = p.rejectedStencil;
                sc.hostMs += p.hostMs, sc.estRsxMs += p.estRsxMs;
            } else if (p.name == name + " map") {
                sc.mapHostMs = p.hostMs, sc.mapEstRsxMs = p.estRsxMs;
                sc.hostMs += p.hostMs, sc.estRsxMs += p.estRsxMs;
            }
        }
        if (opt.sunMapsReadBack && cp.shadowed && i < res.sunMaps.size()) {
            std::vector<uint8_t> map(size_t{cp.fit.mapSize} * cp.fit.mapSize * 4);
            CHECK(runner->rsx().memory().readLocal(res.sunMaps[i], std::as_writable_bytes(std::span(map))));
            sc.mapHash = fnv1a(map.data(), map.size());
        }
        st.sunCascades.push_back(sc);
    }
    if (opt.trace && opt.trace->enabled()) {
        const TraceTrack track{TraceRecorder::kHostPid, 900};
        opt.trace->nameThread(track, "RSX passes");
        const auto spans = observer.spans();
        const uint64_t origin = nowNs() - opt.trace->nowNs();
        for (size_t i = 0; i < spans.size(); ++i)
            if (spans[i].second > spans[i].first)
                opt.trace->complete(graph.passName(static_cast<uint32_t>(i)), "rsx", spans[i].first - origin, spans[i].second - spans[i].first,
                                    {{"frame", static_cast<int64_t>(frame)}}, track);
    }
    const gpu::RsxMemory& mem = runner->rsx().memory();
    if (surfaces.luminance && surfaces.adapted) {
        // For the stats only: the frame itself never reads them back (the tone map samples the
        // adapted value on the RSX).
        uint16_t lum[4], adapted[4];
        CHECK(mem.readLocal(graph.offset(*surfaces.luminance), std::as_writable_bytes(std::span(lum))));
        CHECK(mem.readLocal(graph.offset(*surfaces.adapted), std::as_writable_bytes(std::span(adapted))));
        st.sceneLuminance = std::exp(halfToFloat(lum[0]) + halfToFloat(lum[1]));
        st.adaptedLuminance = halfToFloat(adapted[0]);
    }
    if (wantImages) {
        readImages(mem, res.layout, opt, result.images, st.gbufferHash);
        st.imageHash = fnv1a(result.images.ldr.data(), result.images.ldr.size());
    } else {
        st.imageHash = ldrHash(mem, res.layout, opt);
    }
    return result;
}

FrameRenderer::FrameRenderer() = default;
FrameRenderer::~FrameRenderer() = default;

Result<std::unique_ptr<FrameRenderer>> FrameRenderer::create(const Scene& scene, const RenderOptions& options) {
    std::unique_ptr<FrameRenderer> r(new FrameRenderer());
    r->m_impl = std::make_unique<Impl>(scene, options);
    if (Status s = r->m_impl->init(); !s) return s.error();
    return r;
}

Result<FrameResult> FrameRenderer::render(uint64_t frame, const Camera& camera, bool readImages) {
    return m_impl->render(frame, camera, readImages);
}

const RenderOptions& FrameRenderer::options() const { return m_impl->opt; }

std::string FrameRenderer::graphDot() const { return m_impl->graph.dot(); }

}  // namespace cf::render
