#include "renderer/frame.h"

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "common/check.h"
#include "display/labels.h"
#include "display/runner.h"
#include "frame_images.h"
#include "frame_resources.h"
#include "frame_stats.h"
#include "frame_view.h"
#include "gpu_emu/rsx.h"
#include "passes/commands.h"
#include "programs.h"

// The frame's orchestration: the options checked, the resources placed, and per frame the list of
// display-list jobs — one file per pass under passes/ writes them — run through the display
// runner, then the figures and images read back.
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
    std::unique_ptr<display::DisplayRunner> runner;
    FrameResources res;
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
    // volume passes that read them (kLightCommandWords and the descriptors: under 3 KiB).
    if (opt.blockBytes < kMinBlockBytes || opt.blockBytes > (1u << 20) || opt.blockBytes % 16 != 0)
        return Error{"bad block size", "--block-size",
                     std::to_string(opt.blockBytes) + " is not a multiple of 16 in " + std::to_string(kMinBlockBytes) +
                         " … 1048576 bytes (a block must hold a light's descriptors and volume passes)",
                     ExitCode::kUsage};
    if (opt.inject != alloc::Injection::kNone && opt.allocator != alloc::StrategyKind::kFencedBlocks)
        return Error{"bad option", "--inject", "the injections are bugs of the fenced blocks: use --allocator blocks", ExitCode::kUsage};
    registerPrograms(programs);

    // Local memory: the G-buffer (super-sampled), resolve and LDR targets, then the scene.
    const Layout layout = surfaceLayout(opt);
    const uint64_t need = localMemoryNeed(layout, scene);
    if (scene.lights.size() > kMaxLights)
        return Error{"too many lights", scene.source, std::to_string(scene.lights.size()) + " lights (at most " + std::to_string(kMaxLights) + ")"};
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
    res = uploadResources(runner->rsx().memory(), scene, opt, layout, localBytes);
    return {};
}

Result<FrameResult> FrameRenderer::Impl::render(uint64_t frame, const Camera& camera, bool wantImages) {
    FrameResult result;
    FrameStats& st = result.stats;
    st.frame = frame;
    const double t = static_cast<double>(frame) * opt.frameSeconds;
    const double tPrev = t - opt.frameSeconds;
    const FrameView fv = FrameView::from(camera, opt.width, opt.height);

    const PassContext ctx{scene, opt, res};
    const GeometrySplit split = splitGeometry(ctx, fv, t);
    const std::vector<std::vector<uint32_t>>& parts = split.parts;

    std::atomic<uint64_t> visible{0}, triangles{0};
    std::vector<ListJob> jobs;
    jobs.push_back({"setup", [&](alloc::SubListWriter& w, int) { return writeSetup(w, ctx); }});
    for (size_t j = 0; j < parts.size(); ++j) {
        const bool last = j + 1 == parts.size();
        jobs.push_back({"geometry " + std::to_string(j), [&, j, last](alloc::SubListWriter& w, int) -> Status {
                            Status s = writeGeometry(w, ctx, parts[j], fv, t, tPrev, visible, triangles);
                            if (s && last) s = passEnd(w, kPassGeometry);
                            return s;
                        }});
    }
    if (parts.empty())
        jobs.push_back({"geometry", [](alloc::SubListWriter& w, int) { return passEnd(w, kPassGeometry); }});
    jobs.push_back({"sky", [&](alloc::SubListWriter& w, int) { return writeSky(w, ctx); }});

    // The lights: one job each, out of order on the SPUs like every other list.
    const size_t lightCount = opt.lights ? scene.lights.size() : 0;
    std::vector<LightMode> modes(lightCount, LightMode::kCulled);
    std::vector<uint8_t> shadowed(lightCount, 0);
    std::atomic<uint64_t> casters{0};
    for (size_t i = 0; i < lightCount; ++i) {
        const uint32_t li = static_cast<uint32_t>(i);
        const bool last = i + 1 == lightCount;
        auto finish = [&, last](alloc::SubListWriter& w, Status s) {
            if (s && last) s = passEnd(w, kPassLights);
            return s;
        };
        if (!shadowCandidate(scene, opt, li)) {
            // One job: the light's whole sequence.
            jobs.push_back({"light " + std::to_string(i), [&, li, finish](alloc::SubListWriter& w, int) -> Status {
                                Status s = writeLightState(w, ctx);
                                if (s) s = writeLight(w, ctx, li, fv, LightPart::kWhole);
                                modes[li] = planLight(ctx, li, fv).mode;
                                return finish(w, s);
                            }});
            continue;
        }
        // A shadow-casting spot: its query, then its shadow map (its own job, under conditional
        // rendering on that query), then its shading — three slots, three SPU jobs.
        jobs.push_back({"light " + std::to_string(i) + " query", [&, li](alloc::SubListWriter& w, int) -> Status {
                            Status s = writeLightState(w, ctx);
                            return s ? writeLight(w, ctx, li, fv, LightPart::kBeforeShade) : s;
                        }});
        jobs.push_back({"shadow map " + std::to_string(i), [&, li](alloc::SubListWriter& w, int) -> Status {
                            uint64_t n = 0;
                            Status s = writeShadowMap(w, ctx, li, fv, t, n);
                            casters.fetch_add(n, std::memory_order_relaxed);
                            return s;
                        }});
        jobs.push_back({"light " + std::to_string(i) + " shade", [&, li, finish](alloc::SubListWriter& w, int) -> Status {
                            Status s = writeLightState(w, ctx);
                            if (s) s = writeLight(w, ctx, li, fv, LightPart::kShade);
                            const LightPlan plan = planLight(ctx, li, fv);
                            modes[li] = plan.mode;
                            shadowed[li] = plan.mode != LightMode::kCulled && plan.shadowStrength > 0.0f;
                            return finish(w, s);
                        }});
    }
    if (lightCount == 0)
        jobs.push_back({"lights", [](alloc::SubListWriter& w, int) { return passEnd(w, kPassLights); }});
    jobs.push_back({"post", [&](alloc::SubListWriter& w, int) -> Status {
                        Status s = writeResolve(w, ctx);
                        return s ? writeToneMap(w, ctx) : s;
                    }});

    observer.begin();
    const gpu::RsxCounters c0 = runner->rsx().counters();
    auto r = runner->runFrame(jobs);
    // A violation comes first: a fault or a wrong list after it is its consequence (poisoned
    // memory faults the RSX when it is executed or read as a program).
    if (const display::ReuseReport rr = runner->reuseReport(); rr.violations > 0)
        return Error{"the reuse checker found " + std::to_string(rr.violations) + " violation(s)", "frame " + std::to_string(frame),
                     rr.first.front().describe(), ExitCode::kCheckFailed};
    if (!r) return r.error();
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
    st.objects = split.objects;
    st.objectsVisible = visible.load();
    st.trianglesSubmitted = triangles.load();
    st.displayListJobs = jobs.size();
    st.lights.total = scene.lights.size();
    for (size_t i = 0; i < lightCount; ++i) {
        switch (modes[i]) {
            case LightMode::kCulled: ++st.lights.culled; break;
            case LightMode::kStencil: ++st.lights.stencil; break;
            case LightMode::kDepthBoundsOnly: ++st.lights.depthBoundsOnly; break;
            case LightMode::kInside: ++st.lights.inside; break;
            case LightMode::kFullScreen: ++st.lights.fullScreen; break;
        }
        // The RSX skipped the light's shading when its query counted nothing (read after the
        // frame, for the stats only: the frame itself never reads a report back).
        if (opt.lightQueries && (modes[i] == LightMode::kStencil || modes[i] == LightMode::kDepthBoundsOnly) &&
            runner->rsx().memory().readReport((kFirstLightReport + static_cast<uint32_t>(i)) * gpu::kReportStride).value == 0)
            ++st.lights.skippedByQuery;
    }
    if (!opt.lights) st.lights.culled = st.lights.total;
    for (uint8_t v : shadowed) st.lights.shadowed += v;
    st.lights.shadowCasters = casters.load();
    if (opt.trace && opt.trace->enabled()) {
        const TraceTrack track{TraceRecorder::kHostPid, 900};
        opt.trace->nameThread(track, "RSX passes");
        const auto spans = observer.spans();
        const uint64_t origin = nowNs() - opt.trace->nowNs();
        for (size_t i = 0; i < spans.size(); ++i)
            if (spans[i].second > spans[i].first)
                opt.trace->complete(kPassNames[i], "rsx", spans[i].first - origin, spans[i].second - spans[i].first,
                                    {{"frame", static_cast<int64_t>(frame)}}, track);
    }
    const gpu::RsxMemory& mem = runner->rsx().memory();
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

}  // namespace cf::render
