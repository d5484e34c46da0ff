#include "app/render_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "renderer/bake.h"
#include "renderer/gltf.h"
#include "renderer/image_io.h"
#include "renderer/scene_spec.h"
#include "renderer/street.h"

namespace cf::app {

using render::chooseCamera;
using render::loadScene;
using render::parseSize;

namespace {

std::string fmtMs(double ms) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", ms);
    return b;
}

// --camera-move DX,DY,DZ: metres per frame along the camera's own axes (X right, Y up, Z back).
Result<glm::vec3> parseCameraMove(const std::string& s) {
    if (s.empty()) return glm::vec3(0.0f);
    float x = 0, y = 0, z = 0;
    char extra = 0;
    if (std::sscanf(s.c_str(), "%f,%f,%f%c", &x, &y, &z, &extra) != 3 || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        return Error{"bad camera move", "--camera-move", "'" + s + "' is not DX,DY,DZ (metres per frame, e.g. 0.1,0,0)", ExitCode::kUsage};
    return glm::vec3(x, y, z);
}

}  // namespace

int runRender(const RenderCommandOptions& o, std::ostream& out, std::ostream& err) {
    auto fail = [&](const Error& e) {
        err << "cellframe render: " << e.message() << "\n";
        return static_cast<int>(e.code);
    };
    auto size = parseSize(o.size);
    if (!size) return fail(size.error());
    const auto strategy = alloc::parseStrategy(o.allocator);
    if (!strategy) return fail(Error{"unknown allocator", "--allocator", "'" + o.allocator + "' (use blocks, ring or double)", ExitCode::kUsage});
    const auto injection = alloc::parseInjection(o.inject);
    if (!injection)
        return fail(Error{"unknown injection", "--inject", "'" + o.inject + "' (none, early-free, skip-fence, reuse-unfenced)", ExitCode::kUsage});
    if (o.frames < 1 || o.frames > 100000) return fail(Error{"bad frame count", "--frames", std::to_string(o.frames) + " is not 1 … 100000", ExitCode::kUsage});
    if (o.msaa != 1 && o.msaa != 2 && o.msaa != 4)
        return fail(Error{"bad MSAA mode", "--msaa", std::to_string(o.msaa) + " is not 1, 2 or 4", ExitCode::kUsage});
    if (o.spus < 1 || o.spus > 6) return fail(Error{"bad SPU count", "--spus", std::to_string(o.spus) + " is not 1 … 6", ExitCode::kUsage});
    if (o.sunMsaa != "full" && o.sunMsaa != "reduced" && o.sunMsaa != "per-cascade")
        return fail(Error{"bad sun MSAA mode", "--sun-msaa", "'" + o.sunMsaa + "' is not per-cascade, full or reduced", ExitCode::kUsage});
    if (o.grainOn != "rsx" && o.grainOn != "spu")
        return fail(Error{"bad grain unit", "--grain-on", "'" + o.grainOn + "' is not rsx or spu", ExitCode::kUsage});
    if (!std::isfinite(o.grainStrength) || o.grainStrength < 0.0f || o.grainStrength > 1.0f)
        return fail(Error{"bad grain strength", "--grain-strength", std::to_string(o.grainStrength) + " is not in 0 … 1", ExitCode::kUsage});
    if (o.sunCascades < 1 || o.sunCascades > 4)
        return fail(Error{"bad cascade count", "--sun-cascades", std::to_string(o.sunCascades) + " is not 1 … 4", ExitCode::kUsage});
    if (!(o.sunDistance > 0.0f) || !std::isfinite(o.sunDistance) || o.sunDistance > 1e6f)
        return fail(Error{"bad sun distance", "--sun-distance", "must be a positive number of world units (at most 1e6)", ExitCode::kUsage});
    if (!o.lutPath.empty() && o.noGrade)
        return fail(Error{"conflicting options", "--lut", "a LUT with --no-grade: the LUT would not be used", ExitCode::kUsage});
    const auto cameraMove = parseCameraMove(o.cameraMove);
    if (!cameraMove) return fail(cameraMove.error());
    if (!o.capturePath.empty())
        return fail(Error{"captures are not written yet", "--capture", "the capture file format is not implemented", ExitCode::kUsage});

    std::error_code ec;
    std::filesystem::create_directories(o.outDir, ec);
    if (ec || !std::filesystem::is_directory(o.outDir))
        return fail(Error{"cannot create the output directory", o.outDir, ec ? ec.message() : "not a directory"});

    auto scene = loadScene(o.scene, o.detail);
    if (!scene) return fail(scene.error());
    auto camera = chooseCamera(*scene, o.camera);
    if (!camera) return fail(camera.error());
    if (!o.exportGltf.empty())
        if (Status s = render::exportGltf(*scene, o.exportGltf); !s) return fail(s.error());

    TraceRecorder trace;
    trace.setEnabled(!o.tracePath.empty());
    render::RenderOptions ro;
    ro.width = size->first;
    ro.height = size->second;
    ro.msaa = o.msaa;
    ro.spus = o.spus;
    ro.allocator = *strategy;
    ro.blockCount = o.blocks;
    ro.blockBytes = o.blockSize;
    ro.inject = *injection;
    ro.checkReuse = o.checkReuse || *injection != alloc::Injection::kNone;
    ro.zcull = !o.noZcull;
    ro.reference = o.reference;
    ro.sunShadowLayer = true;  // gbuffer.exr's sun.shadow
    ro.lights = !o.noLights;
    ro.shadows = !o.noShadows;
    ro.lightStencil = !o.noLightStencil;
    ro.lightDepthBounds = !o.noDepthBounds;
    ro.lightQueries = !o.noLightQueries;
    ro.smallLightFraction = o.smallLightFraction;
    ro.sun = !o.noSun;
    ro.transparent = !o.noTransparent;
    ro.lightning = o.lightning;
    if (o.lightning && scene->sun.flashes.empty())
        return fail(Error{"no lightning in the scene", "--lightning", scene->source + " has no flash sequence (builtin:street has one)",
                          ExitCode::kUsage});
    ro.sunCascades = o.sunCascades;
    ro.sunDistance = o.sunDistance;
    ro.sunStable = !o.noStableCsm;
    ro.sunMask = !o.noSunMask;
    ro.particles = !o.noParticles;
    ro.coronas = !o.noCoronas;
    ro.particlesHalfRes = o.particlesHalfRes;
    ro.sunDepthBounds = !o.noCascadeDepthBounds;
    ro.sunCasterCulling = !o.noCasterCulling;
    ro.sunMsaa = o.sunMsaa == "full" ? render::RenderOptions::SunMsaa::kFull
               : o.sunMsaa == "reduced" ? render::RenderOptions::SunMsaa::kReduced : render::RenderOptions::SunMsaa::kPerCascade;
    ro.motionBlur = !o.noMotionBlur;
    ro.motionBlurScale = o.motionBlurScale;
    ro.motionBlurMax = o.motionBlurMax;
    ro.dof = !o.noDof;
    ro.focusDistance = o.focusDistance;
    ro.aperture = o.aperture;
    ro.bloom = !o.noBloom;
    ro.bloomThreshold = o.bloomThreshold;
    ro.bloomIntensity = o.bloomIntensity;
    ro.exposure = o.exposure;
    ro.autoExposure = !o.noAutoExposure;
    ro.exposureKey = o.exposureKey;
    ro.adaptationRate = o.adaptationRate;
    ro.whitePoint = o.whitePoint;
    ro.grading = !o.noGrade;
    ro.lutPath = o.lutPath;
    ro.vignette = !o.noVignette;
    ro.vignetteStrength = o.vignetteStrength;
    ro.grain = !o.noGrain;
    ro.grainSeed = o.grainSeed;
    ro.grainStrength = o.grainStrength;
    ro.grainOn = o.grainOn == "rsx" ? render::RenderOptions::GrainOn::kRsx : render::RenderOptions::GrainOn::kSpu;
    ro.rasterThreads = o.rasterThreads;
    ro.trace = o.tracePath.empty() ? nullptr : &trace;
    auto renderer = render::FrameRenderer::create(*scene, ro);
    if (!renderer) return fail(renderer.error());
    if (!o.graphPath.empty()) {
        const std::string dot = (*renderer)->graphDot();
        if (Status s = render::writeFileAtomic(o.graphPath, std::span(reinterpret_cast<const uint8_t*>(dot.data()), dot.size())); !s)
            return fail(s.error());
    }

    std::optional<render::FrameResult> last;
    std::vector<double> hostMs;
    for (uint32_t f = 0; f < o.frames; ++f) {
        // Frame f's camera: the chosen one moved f steps along its own axes.
        render::Camera frameCamera = *camera;
        if (f > 0 && *cameraMove != glm::vec3(0.0f)) frameCamera.world = glm::translate(camera->world, *cameraMove * static_cast<float>(f));
        auto r = (*renderer)->render(f, frameCamera, f + 1 == o.frames);
        if (!r) {
            if (o.frames > 1 && !o.quiet) err << "\n";
            return fail(r.error());
        }
        hostMs.push_back(r->stats.hostMs);
        if (o.frames > 1 && !o.quiet) {
            err << "\rframe " << (f + 1) << "/" << o.frames << "  " << fmtMs(r->stats.hostMs) << " ms" << std::flush;
            if (f + 1 == o.frames) err << "\n";
        }
        last = std::move(*r);
    }
    const render::FrameImages& img = last->images;
    const std::string dir = o.outDir + "/";
    if (Status s = render::writePng(dir + "frame.png", img.width, img.height, img.ldr); !s) return fail(s.error());
    if (Status s = render::writeExrRgbaHalf(dir + "frame.exr", img.width, img.height, img.hdr); !s) return fail(s.error());
    std::vector<render::ExrChannel> channels;
    for (const auto& c : img.gbuffer) channels.push_back({c.name, c.data, false});
    if (Status s = render::writeExrChannels(dir + "gbuffer.exr", img.width, img.height, channels); !s) return fail(s.error());

    nlohmann::json stats = nlohmann::json::parse(render::frameStatsJson(last->stats, *scene, ro));
    stats["frames"] = o.frames;
    std::vector<double> sorted = hostMs;
    std::sort(sorted.begin(), sorted.end());
    stats["host_ms_median"] = sorted[sorted.size() / 2];
    stats["camera"] = camera->name;
    if (!o.cameraMove.empty()) stats["camera_move"] = {cameraMove->x, cameraMove->y, cameraMove->z};
    stats["triangles"] = scene->triangleCount();
    const std::string text = stats.dump(2) + "\n";
    const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(text.data()), text.size());
    if (Status s = render::writeFileAtomic(dir + "stats.json", bytes); !s) return fail(s.error());
    if (!o.statsPath.empty())
        if (Status s = render::writeFileAtomic(o.statsPath, bytes); !s) return fail(s.error());
    if (!o.tracePath.empty())
        if (Status s = trace.writeJson(o.tracePath); !s) return fail(s.error());

    if (o.json) {
        out << text;
    } else {
        const render::FrameStats& st = last->stats;
        char line[256];
        out << scene->source << "  " << img.width << "x" << img.height << "  " << o.msaa << "x MSAA  " << o.spus << " SPUs  "
            << o.allocator << "  camera " << camera->name << "\n";
        std::snprintf(line, sizeof line, "%-10s %9s %9s %12s %12s %10s\n", "pass", "host ms", "rsx ms", "fragments", "rej. depth", "draws");
        out << line;
        for (const render::PassStats& p : st.passes) {
            std::snprintf(line, sizeof line, "%-10s %9.2f %9.2f %12llu %12llu %10llu\n", p.name.c_str(), p.hostMs, p.estRsxMs,
                          static_cast<unsigned long long>(p.fragmentsShaded), static_cast<unsigned long long>(p.rejectedDepth),
                          static_cast<unsigned long long>(p.draws));
            out << line;
        }
        std::snprintf(line, sizeof line,
                      "frame %.1f ms host, %.2f ms est. RSX; %llu/%llu objects visible; %llu command bytes in %llu blocks; image %016llx\n",
                      st.hostMs, st.estRsxMs, static_cast<unsigned long long>(st.objectsVisible),
                      static_cast<unsigned long long>(st.objects), static_cast<unsigned long long>(st.commandBytes),
                      static_cast<unsigned long long>(st.blocksUsed), static_cast<unsigned long long>(st.imageHash));
        out << line << "wrote " << dir << "frame.png, frame.exr, gbuffer.exr, stats.json\n";
    }
    return 0;
}

}  // namespace cf::app
