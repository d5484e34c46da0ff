// cellframe: the command line. Subcommands are registered only once they work.
#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "app/disasm_command.h"
#include "app/replay_command.h"
#include "app/render_command.h"
#include "app/stress_command.h"
#include "bench/alloc_bench.h"
#include "bench/frame_bench.h"
#include "bench/jobs_bench.h"
#include "bench/raster_bench.h"
#include "common/error.h"

namespace {

int fail(const cf::Error& e) {
    std::fprintf(stderr, "cellframe: error: %s\n", e.message().c_str());
    return static_cast<int>(e.code);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App cli{"cellframe: a simulator of the PlayStation 3 rendering architecture of Killzone 2 "
                 "(SPU-written display lists, fence-guarded blocks, an emulated RSX)",
                 "cellframe"};
    cli.set_version_flag("--version", "cellframe " CELLFRAME_VERSION);
    cli.require_subcommand(1);

    cf::app::DisasmOptions disasm;
    CLI::App* disasmCmd = cli.add_subcommand("disasm", "List a command stream: one line per RSX command");
    disasmCmd->add_option("FILE", disasm.path, "The stream to list")->required();
    disasmCmd->add_flag("--raw", disasm.raw, "FILE holds raw little-endian 32-bit RSX words");

    cf::app::ReplayOptions replay;
    bool replayJson = false;
    CLI::App* replayCmd = cli.add_subcommand("replay", "Execute a command stream on a fresh emulated RSX and report the outcome");
    replayCmd->add_option("FILE", replay.path, "The stream to execute")->required();
    replayCmd->add_flag("--raw", replay.raw, "FILE holds raw little-endian 32-bit RSX words (placed at IO offset 0)");
    replayCmd->add_flag("--json", replayJson, "Print the outcome as JSON on stdout");
    replayCmd->add_option("--watchdog-ms", replay.watchdogMs, "A wait longer than this is a hang fault")
        ->check(CLI::PositiveNumber);

    CLI::App* benchCmd = cli.add_subcommand("bench", "Strategy benchmarks");
    benchCmd->require_subcommand(1);
    cf::bench::JobsBenchCommand benchJobs;
    CLI::App* benchJobsCmd =
        benchCmd->add_subcommand("jobs", "The SPU pool against oneTBB: empty jobs, fork/join, parallel-for, DMA");
    benchJobsCmd->add_flag("--json", benchJobs.json, "One JSON object per case on stdout");
    benchJobsCmd->add_option("--csv", benchJobs.csvPath, "Also write the results as CSV to FILE");
    benchJobsCmd->add_flag("--quick", benchJobs.options.quick, "Small sizes and 3 repetitions (a smoke run)");
    benchJobsCmd->add_option("--reps", benchJobs.options.repetitions, "Repetitions per case (median reported)");
    benchJobsCmd->add_option("--spus", benchJobs.options.spus, "SPU counts to run (default 1..6)")->delimiter(',');
    benchJobsCmd->add_option("--case", benchJobs.options.cases, "Run only these cases")->delimiter(',');

    cf::bench::AllocBenchCommand benchAlloc;
    CLI::App* benchAllocCmd = benchCmd->add_subcommand(
        "alloc", "The command-memory strategies (blocks, ring, double) on a synthetic frame workload: memory, stalls, claim cost");
    benchAllocCmd->add_flag("--json", benchAlloc.json, "One JSON object per case on stdout");
    benchAllocCmd->add_option("--csv", benchAlloc.csvPath, "Also write the results as CSV to FILE");
    benchAllocCmd->add_option("--plot", benchAlloc.plotPath, "Also draw peak memory and stalls per strategy to FILE.png (needs python3-matplotlib)");
    benchAllocCmd->add_flag("--quick", benchAlloc.options.quick, "Few frames, few cases, 1 repetition (a smoke run)");
    benchAllocCmd->add_option("--reps", benchAlloc.options.repetitions, "Repetitions per case (median reported)")
        ->check(CLI::Range(1, 100));
    benchAllocCmd->add_option("--frames", benchAlloc.options.frames, "Frames per case and repetition")
        ->check(CLI::Range(uint64_t{1}, uint64_t{1'000'000}));
    benchAllocCmd->add_option("--spus", benchAlloc.options.spus, "SPU counts to run (default 1..6)")->delimiter(',');
    benchAllocCmd->add_option("--block-size", benchAlloc.options.blockSizes, "Block (chunk) sizes in bytes (default 1024,4096,16384)")
        ->delimiter(',');
    benchAllocCmd->add_option("--strategy", benchAlloc.options.strategies, "Strategies to run: blocks, ring, double (default all)")
        ->delimiter(',');
    benchAllocCmd->add_option("--gpu", benchAlloc.options.gpu, "RSX consumption: model (the timing model's speed) or fast");
    benchAllocCmd->add_option("--pool", benchAlloc.options.poolBytes, "Fenced blocks' pool in bytes (2..184 blocks; default 131072)");
    benchAllocCmd->add_option("--jobs", benchAlloc.options.jobsPerFrame, "Display-list jobs per frame");
    benchAllocCmd->add_option("--seed", benchAlloc.options.seed, "Seed of the frame content");

    cf::app::RenderCommandOptions render;
    CLI::App* renderCmd = cli.add_subcommand(
        "render", "Render a frame: the built-in level or a glTF file in; frame.png, frame.exr, gbuffer.exr and stats out");
    renderCmd->add_option("--scene", render.scene, "builtin:street, FILE.gltf or FILE.glb");
    renderCmd->add_option("--camera", render.camera, "Camera name or index (default: the scene's first, else one framing the scene)");
    renderCmd->add_option("--size", render.size, "Image size WIDTHxHEIGHT");
    renderCmd->add_option("--msaa", render.msaa, "Samples per pixel: 1, 2 (diagonal) or 4 (square)");
    renderCmd->add_option("--spus", render.spus, "SPU worker threads writing the display lists (1..6)");
    renderCmd->add_option("--allocator", render.allocator, "Command memory: blocks (fence-guarded), ring or double");
    renderCmd->add_flag("--reference", render.reference, "Every light as a brute-force full-screen pass: no stencil, depth bounds or queries");
    renderCmd->add_flag("--no-lights", render.noLights, "Skip the light passes");
    renderCmd->add_flag("--no-shadows", render.noShadows, "Lights without shadow maps");
    renderCmd->add_flag("--no-light-stencil", render.noLightStencil, "Lights without the stencil mark pass (depth bounds only)");
    renderCmd->add_flag("--no-depth-bounds", render.noDepthBounds, "Lights without the depth bounds test");
    renderCmd->add_flag("--no-light-queries", render.noLightQueries, "Lights without occlusion queries and conditional rendering");
    renderCmd->add_flag("--no-zcull", render.noZcull, "The RSX without ZCULL (coarse per-block rejection): more per-sample work, the same image");
    renderCmd->add_flag("--lightning", render.lightning, "Play the scene's lightning flashes (builtin:street has a sequence) over --frames");
    renderCmd->add_flag("--no-transparent", render.noTransparent,
                        "Leave the transparent objects (glTF BLEND materials, the street's glass) out: the forward pass draws none");
    renderCmd->add_flag("--no-sun", render.noSun, "No sunlight (the baked sun occlusion still darkens nothing)");
    renderCmd->add_option("--sun-cascades", render.sunCascades, "The sun's cascades, 1 … 4 (the furthest is unshadowed)");
    renderCmd->add_option("--sun-distance", render.sunDistance, "The view depth the cascades split up to (the last reaches on to infinity)");
    renderCmd->add_flag("--no-stable-csm", render.noStableCsm, "Unstable cascades: axes turning with the camera, tight fit, no texel snapping (shimmer)");
    renderCmd->add_flag("--no-sun-mask", render.noSunMask, "The sun's passes without the sun-occlusion stencil mask");
    renderCmd->add_flag("--no-cascade-depth-bounds", render.noCascadeDepthBounds,
                        "The sun's cascade passes without depth bounds (each would light every pixel: for the cost only)");
    renderCmd->add_flag("--no-caster-culling", render.noCasterCulling, "Every shadow caster into every sun cascade");
    renderCmd->add_option("--sun-msaa", render.sunMsaa, "The sun's MSAA mode: per-cascade (default), full or reduced");
    renderCmd->add_flag("--no-particles", render.noParticles, "Leave out the forward pass's particles (smoke, sparks, dust)");
    renderCmd->add_flag("--particles-half-res", render.particlesHalfRes,
                        "The particles at half resolution (over a half-size depth), upsampled into the frame by depth");
    renderCmd->add_flag("--no-coronas", render.noCoronas, "Leave out the lights' coronas (occlusion-queried flares)");
    renderCmd->add_option("--small-light", render.smallLightFraction, "Lights smaller than this fraction of the diagonal FOV skip the stencil pass");
    renderCmd->add_option("--frames", render.frames, "Frames to render (scene time advances 1/30 s a frame); images of the last");
    renderCmd->add_option("--camera-move", render.cameraMove,
                          "Move the camera DX,DY,DZ metres every frame along its own axes (X right, Y up, Z back); RT2 carries the motion");
    renderCmd->add_option("--out", render.outDir, "Output directory");
    renderCmd->add_option("--stats", render.statsPath, "Also write the stats JSON to FILE");
    renderCmd->add_option("--trace", render.tracePath, "Write a Chrome/Perfetto trace (SPU jobs, RSX passes) to FILE");
    renderCmd->add_option("--graph", render.graphPath,
                          "Write the frame's pass graph (passes, surfaces, their sizes and places) to FILE in Graphviz's dot language");
    renderCmd->add_option("--capture", render.capturePath, "Write the frame's command stream to FILE (not implemented yet)");
    renderCmd->add_option("--export-gltf", render.exportGltf, "Write the (baked) scene as glTF 2.0 to FILE.glb or FILE.gltf");
    renderCmd->add_option("--exposure", render.exposure, "The fixed exposure (a multiplier of the HDR image) with --no-auto-exposure");
    renderCmd->add_flag("--no-auto-exposure", render.noAutoExposure,
                        "No log-average luminance and adaptation: the tone map scales by the fixed --exposure");
    renderCmd->add_option("--exposure-key", render.exposureKey, "The key value a the log-average luminance maps to (0.18)");
    renderCmd->add_option("--adaptation-rate", render.adaptationRate,
                          "Exposure adaptation per second: each frame moves 1 - exp(-rate dt) of the way to the frame's luminance (1.5)");
    renderCmd->add_option("--white-point", render.whitePoint, "The tone map's white point: the exposed luminance mapped to white (4)");
    renderCmd->add_flag("--no-grade", render.noGrade, "No colour grading");
    renderCmd->add_option("--lut", render.lutPath, "Grade through this 3D LUT (.cube; default: a neutral 32^3 table)");
    renderCmd->add_flag("--no-vignette", render.noVignette, "No vignette");
    renderCmd->add_option("--vignette-strength", render.vignetteStrength, "The vignette's darkening at the corners, 0..1 (0.35)");
    renderCmd->add_flag("--no-motion-blur", render.noMotionBlur, "No motion blur (the post chain's first pass, along RT2's motion)");
    renderCmd->add_option("--motion-blur-scale", render.motionBlurScale,
                          "Motion blur's shutter: the fraction of a frame's motion blurred (0 … 4, default 0.5)");
    renderCmd->add_option("--motion-blur-max", render.motionBlurMax, "Motion blur's longest blur in pixels (0 … 64, default 24)");
    renderCmd->add_flag("--no-dof", render.noDof, "No depth of field");
    renderCmd->add_option("--focus-distance", render.focusDistance, "Depth of field: the view depth in focus, metres (default 6)");
    renderCmd->add_option("--aperture", render.aperture,
                          "Depth of field: the circle of confusion's radius at infinity, pixels at 720 lines (0 … 32, default 3)");
    renderCmd->add_flag("--no-bloom", render.noBloom, "No bloom");
    renderCmd->add_option("--bloom-threshold", render.bloomThreshold, "Bloom: the luminance above which radiance blooms (default 2)");
    renderCmd->add_option("--bloom-intensity", render.bloomIntensity, "Bloom: the bloom's scale when added back (0 … 16, default 0.15)");
    renderCmd->add_flag("--no-grain", render.noGrain, "No film grain (the last LDR pass)");
    renderCmd->add_option("--grain-seed", render.grainSeed, "Film grain seed (the noise varies with it and the frame)");
    renderCmd->add_option("--grain-strength", render.grainStrength, "Film grain strength, 0 … 1 (default 0.08)");
    renderCmd->add_option("--grain-on", render.grainOn,
                          "Where the film grain runs: spu (RSX copy to main memory, SPU tiles, semaphore handshake; default) or rsx "
                          "(a fragment program); the same image");
    renderCmd->add_option("--detail", render.detail, "builtin:street's tessellation and scatter density (1 = full)");
    renderCmd->add_option("--raster-threads", render.rasterThreads, "The RSX's tile threads (0 = one per host core)");
    renderCmd->add_option("--blocks", render.blocks, "Fence-guarded blocks, 2..184");
    renderCmd->add_option("--block-size", render.blockSize, "Bytes per block (chunk for ring and double)");
    renderCmd->add_flag("--check-reuse", render.checkReuse,
                        "Run the independent reuse checker (and block poisoning) over the frame's display lists; exit 5 on a violation");
    renderCmd->add_option("--inject", render.inject, "A deliberate allocator bug the checker must catch: early-free, skip-fence, reuse-unfenced");
    renderCmd->add_flag("--json", render.json, "Print the stats JSON on stdout instead of the table");
    renderCmd->add_flag("--quiet", render.quiet, "No progress line");

    cf::app::StressOptions stress;
    CLI::App* stressCmd = cli.add_subcommand(
        "stress", "Fence-reuse stress: the display-list runner under random SPU/RSX timing, checked independently of the fences");
    stressCmd->add_option("--workload", stress.workload, "synthetic (state-command lists) or frame (the renderer's own display lists)");
    stressCmd->add_option("--seconds", stress.seconds, "How long to run");
    stressCmd->add_option("--spus", stress.spus, "SPU worker threads (1..6)");
    stressCmd->add_option("--allocator", stress.allocator, "Command memory: blocks (fence-guarded), ring or double");
    stressCmd->add_option("--blocks", stress.blocks, "Number of fence-guarded blocks, 2..184 (default: synthetic 16, frame 184)");
    stressCmd->add_option("--block-size", stress.blockSize, "Bytes per block (default: synthetic 1024, frame 4096)");
    stressCmd->add_option("--seed", stress.seed, "Seed of the frame content and the timing");
    stressCmd->add_option("--inject", stress.inject, "A deliberate bug: none, early-free, skip-fence, reuse-unfenced");
    stressCmd->add_option("--scene", stress.scene, "The frame workload's scene: builtin:street, FILE.gltf or FILE.glb");
    stressCmd->add_option("--camera", stress.camera, "The frame workload's camera (name or index)");
    stressCmd->add_option("--size", stress.size, "The frame workload's image size WIDTHxHEIGHT");
    stressCmd->add_option("--msaa", stress.msaa, "The frame workload's samples per pixel: 1, 2 or 4");
    stressCmd->add_option("--detail", stress.detail, "builtin:street's density for the frame workload (default 0.25)");
    stressCmd->add_flag("--json", stress.json, "Print the result as JSON on stdout");

    cf::bench::RasterBenchCommand benchRaster;
    CLI::App* benchRasterCmd = benchCmd->add_subcommand(
        "raster", "The rasterizer on llvmpipe's workloads: G-buffer grids, MSAA, resolve, sun, PCF, 100 lights");
    benchRasterCmd->add_flag("--json", benchRaster.json, "One JSON object per case and thread count on stdout");
    benchRasterCmd->add_option("--csv", benchRaster.csvPath, "Also write the results as CSV to FILE");
    benchRasterCmd->add_option("--reps", benchRaster.options.repetitions, "Repetitions per case (median reported)")
        ->check(CLI::PositiveNumber);
    benchRasterCmd->add_option("--threads", benchRaster.options.threads, "Raster thread counts to run (default 1,2)")
        ->delimiter(',');
    benchRasterCmd->add_option("--case", benchRaster.options.only, "Run only this case");
    benchRasterCmd->add_option("--peer", benchRaster.peer,
                               "Also run the cases on llvmpipe (EGL surfaceless) at each thread count in this invocation")
        ->check(CLI::IsMember({"llvmpipe"}));
    // The peer's child process (`--peer llvmpipe` starts it with the driver's environment); hidden.
    cf::bench::RasterPeerCommand benchRasterPeer;
    CLI::App* benchRasterPeerCmd = benchCmd->add_subcommand("raster-peer", "The llvmpipe peer of bench raster, in this process");
    benchRasterPeerCmd->group("");
    benchRasterPeerCmd->add_option("--reps", benchRasterPeer.repetitions)->check(CLI::PositiveNumber);
    benchRasterPeerCmd->add_option("--case", benchRasterPeer.only);

    cf::bench::FrameBenchCommand benchFrame;
    CLI::App* benchFrameCmd = benchCmd->add_subcommand(
        "frame", "The built-in level through the whole frame at 1280x720 2x MSAA: median host and est. RSX time per pass");
    benchFrameCmd->add_flag("--json", benchFrame.json, "One JSON object on stdout");
    benchFrameCmd->add_option("--csv", benchFrame.csvPath, "Also write the passes as CSV to FILE");
    benchFrameCmd->add_flag("--quick", benchFrame.quick, "320x180, detail 0.25, 2 frames (a smoke run)");
    benchFrameCmd->add_option("--frames", benchFrame.frames, "Timed frames (after one warm-up frame)")->check(CLI::PositiveNumber);
    benchFrameCmd->add_option("--scene", benchFrame.scene, "builtin:street, FILE.gltf or FILE.glb");
    benchFrameCmd->add_option("--size", benchFrame.size, "Image size WIDTHxHEIGHT");
    benchFrameCmd->add_option("--msaa", benchFrame.msaa, "1, 2 or 4");
    benchFrameCmd->add_option("--spus", benchFrame.spus, "SPU worker threads (1..6)");
    benchFrameCmd->add_option("--raster-threads", benchFrame.rasterThreads, "The RSX's tile threads (0 = one per host core)");
    benchFrameCmd->add_option("--detail", benchFrame.detail, "builtin:street's density (1 = full)");

    // CLI11 reports an unknown subcommand only as "a subcommand is required"; name it instead.
    std::string known;
    bool isKnown = false;
    for (CLI::App* sub : cli.get_subcommands({})) {
        known += (known.empty() ? "" : ", ") + sub->get_name();
        if (argc > 1 && sub->check_name(argv[1])) isKnown = true;
    }
    if (argc > 1 && argv[1][0] != '-' && !isKnown) {
        std::fprintf(stderr, "cellframe: error: unknown subcommand '%s' (available: %s)\n", argv[1], known.c_str());
        return static_cast<int>(cf::ExitCode::kUsage);
    }
    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = cli.exit(e);
        return code == 0 ? 0 : static_cast<int>(cf::ExitCode::kUsage);
    }

    if (disasmCmd->parsed()) {
        cf::Status s = cf::app::runDisasm(disasm, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    if (replayCmd->parsed()) {
        auto r = cf::app::replayRaw(replay);
        if (!r) return fail(r.error());
        std::cout << (replayJson ? r->json.dump(2) + "\n" : cf::app::formatReplayTable(*r));
        std::cout.flush();
        if (r->fault) {
            std::fprintf(stderr, "cellframe: RSX fault (%s) at get=0x%x, word 0x%08x: %s\n",
                         cf::gpu::faultKindName(r->fault->kind), r->fault->get, r->fault->word, r->fault->message.c_str());
            return static_cast<int>(cf::ExitCode::kGpuFault);
        }
        return 0;
    }
    if (stressCmd->parsed()) return cf::app::runStress(stress, std::cout, std::cerr);
    if (renderCmd->parsed()) return cf::app::runRender(render, std::cout, std::cerr);
    if (benchRasterCmd->parsed()) {
        cf::Status s = cf::bench::runRasterBenchCommand(benchRaster, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    if (benchRasterPeerCmd->parsed()) {
        // A failure is reported as a JSON line on stdout, which the parent reads and prints.
        cf::Status s = cf::bench::runRasterPeerCommand(benchRasterPeer, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : static_cast<int>(s.error().code);
    }
    if (benchFrameCmd->parsed()) {
        cf::Status s = cf::bench::runFrameBenchCommand(benchFrame, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    if (benchAllocCmd->parsed()) {
        cf::Status s = cf::bench::runAllocBenchCommand(benchAlloc, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    if (benchJobsCmd->parsed()) {
        cf::Status s = cf::bench::runJobsBenchCommand(benchJobs, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    return static_cast<int>(cf::ExitCode::kUsage);
}
