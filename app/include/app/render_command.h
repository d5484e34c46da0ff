// `cellframe render`: a scene in (the built-in level or a glTF file), a finished frame out —
// frame.png, frame.exr, gbuffer.exr, stats JSON and optionally a trace (DESIGN.md
// "Command-line contract").
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include "common/error.h"
#include "renderer/frame.h"
#include "renderer/scene.h"

namespace cf::app {

struct RenderCommandOptions {
    std::string scene = "builtin:street";
    std::string camera;          // name or index; empty = the scene's first, else a framing one
    std::string size = "1280x720";
    uint32_t msaa = 2;
    int spus = 6;
    std::string allocator = "blocks";
    uint32_t blocks = 184;
    uint32_t blockSize = 4096;
    bool checkReuse = false;
    bool noZcull = false;
    std::string inject = "none";  // implies checkReuse
    bool reference = false;
    bool noLights = false, noShadows = false, noLightStencil = false, noDepthBounds = false, noLightQueries = false;
    float smallLightFraction = 0.2f;
    // The sun (RenderOptions' sun switches).
    bool lightning = false;
    bool noTransparent = false;
    bool noParticles = false, noCoronas = false, particlesHalfRes = false;
    bool noSun = false, noStableCsm = false, noSunMask = false, noCascadeDepthBounds = false, noCasterCulling = false;
    uint32_t sunCascades = 4;
    float sunDistance = 60.0f;
    std::string sunMsaa = "per-cascade";
    // The HDR post chain (RenderOptions' post switches and parameters).
    bool noMotionBlur = false, noDof = false, noBloom = false;
    float motionBlurScale = 0.5f, motionBlurMax = 24.0f;
    float focusDistance = 6.0f, aperture = 3.0f;
    float bloomThreshold = 2.0f, bloomIntensity = 0.15f;
    uint32_t frames = 1;
    std::string cameraMove;      // "DX,DY,DZ": metres per frame along the camera's axes; empty = still
    std::string outDir = "out";
    std::string statsPath;       // also write the stats here
    std::string tracePath;
    std::string graphPath;  // --graph: the frame's pass graph as a Graphviz dot file
    std::string capturePath;
    std::string exportGltf;      // write the scene (after the bake) as glTF here
    float exposure = 1.0f;
    // The post chain (docs/RENDERER.md "Post chain: exposure, tone map, grading, vignette").
    bool noAutoExposure = false;
    float exposureKey = 0.18f;
    float adaptationRate = 1.5f;
    float whitePoint = 4.0f;
    bool noGrade = false;
    std::string lutPath;
    bool noVignette = false;
    float vignetteStrength = 0.35f;
    // Film grain (RenderOptions::grain…).
    bool noGrain = false;
    uint32_t grainSeed = 1;
    float grainStrength = 0.08f;
    std::string grainOn = "spu";
    float detail = 1.0f;         // builtin:street only
    uint32_t rasterThreads = 0;
    bool json = false;           // stats JSON on stdout instead of the table
    bool quiet = false;          // no progress line
};

// Runs the command; returns the exit code of the contract, printing errors to `err`.
int runRender(const RenderCommandOptions& o, std::ostream& out, std::ostream& err);

}  // namespace cf::app
