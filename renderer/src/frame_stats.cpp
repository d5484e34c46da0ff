#include "frame_stats.h"

#include <chrono>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace cf::render {

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

std::string frameStatsJson(const FrameStats& s, const Scene& scene, const RenderOptions& o) {
    using nlohmann::json;
    char hash[24], ghash[24];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(s.imageHash));
    std::snprintf(ghash, sizeof ghash, "%016llx", static_cast<unsigned long long>(s.gbufferHash));
    json passes = json::array();
    for (const PassStats& p : s.passes) {
        json e = {{"name", p.name}, {"host_ms", p.hostMs}, {"est_rsx_ms", p.estRsxMs}};
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Pass(e[key] = p.name;)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
        passes.push_back(std::move(e));
    }
    size_t shadowCasting = 0;
    for (const Light& l : scene.lights) shadowCasting += l.castsShadows;
    json j = {
        {"scene", scene.source},
        {"frame", s.frame},
        {"size", {o.width, o.height}},
        {"msaa", o.msaa},
        {"spus", o.spus},
        {"allocator", std::string(alloc::strategyName(o.allocator))},
        {"image_hash", hash},
        {"gbuffer_hash", ghash},
        {"host_ms", s.hostMs},
        {"est_rsx_ms", s.estRsxMs},
        {"rsx_starvation_ms", s.starvationMs},
        {"spu_stall_ms", s.spuStallMs},
        {"ppu_wait_ms", s.ppuWaitMs},
        {"passes", passes},
        {"fragments_shaded", s.fragmentsShaded},
        {"command_bytes", s.commandBytes},
        {"gpu_data_bytes", s.dataBytes},
        {"blocks_used", s.blocksUsed},
        {"chunks", s.chunks},
        {"peak_command_memory", s.peakCommandMemory},
        {"display_list_jobs", s.displayListJobs},
        {"objects", {{"total", s.objects}, {"visible", s.objectsVisible}, {"culled", s.objects - s.objectsVisible}}},
        {"triangles_submitted", s.trianglesSubmitted},
        {"lights", {{"total", s.lights.total}, {"culled", s.lights.culled}, {"skipped_by_query", s.lights.skippedByQuery},
                    {"stencil", s.lights.stencil}, {"depth_bounds_only", s.lights.depthBoundsOnly}, {"inside", s.lights.inside},
                    {"full_screen", s.lights.fullScreen}, {"shadow_casting", shadowCasting}, {"shadowed", s.lights.shadowed},
                    {"shadow_casters", s.lights.shadowCasters}}},
        {"transparent", {{"enabled", o.transparent}, {"objects", s.transparent.objects}, {"uber_lights", s.transparent.uberLights}}},
        {"reference", o.reference},
    };
    if (!s.sunCascades.empty()) {
        json cascades = json::array();
        for (const FrameStats::SunCascade& c : s.sunCascades) {
            json cj = {{"near", c.zNear},
                       {"far", c.zFar > 0 ? json(c.zFar) : json(nullptr)},
                       {"shadowed", c.mapSize > 0},
                       {"map_size", c.mapSize},
                       {"texel", c.texel},
                       {"pcf_taps", c.taps},
                       {"msaa", c.reduced ? "reduced" : "full"},
                       {"casters", {{"considered", c.casters}, {"culled_frustum", c.culledFrustum}, {"culled_reach", c.culledReach},
                                    {"culled_size", c.culledSize}, {"drawn", c.drawn}}},
                       {"pixels_lit", c.pixelsLit},
                       {"samples_rejected", {{"depth_bounds", c.rejectedDepthBounds}, {"mask", c.rejectedMask}}},
                       {"host_ms", c.hostMs},
                       {"est_rsx_ms", c.estRsxMs},
                       {"map_host_ms", c.mapHostMs},
                       {"map_est_rsx_ms", c.mapEstRsxMs}};
            if (o.sunMapsReadBack && c.mapSize > 0) {
                char mh[24];
                std::snprintf(mh, sizeof mh, "%016llx", static_cast<unsigned long long>(c.mapHash));
                cj["map_hash"] = mh;
            }
            cascades.push_back(cj);
        }
        j["sun"] = {{"cascades", cascades}, {"intensity", s.sunIntensity}, {"baked_objects", s.sunBakedObjects}, {"lightning", o.lightning}, {"split_lambda", o.sunLambda}, {"distance", o.sunDistance}, {"stable", o.sunStable},
                    {"mask", o.sunMask}, {"depth_bounds", o.sunDepthBounds}, {"caster_culling", o.sunCasterCulling}};
    }
    j["post"] = {{"auto_exposure", o.autoExposure},
                 {"scene_luminance", o.autoExposure ? json(s.sceneLuminance) : json(nullptr)},
                 {"adapted_luminance", o.autoExposure ? json(s.adaptedLuminance) : json(nullptr)},
                 {"exposure_key", o.exposureKey},
                 {"adaptation_rate", o.adaptationRate},
                 {"fixed_exposure", o.exposure},
                 {"white_point", o.whitePoint},
                 {"grading", o.grading},
                 {"lut", o.grading ? json(o.lutPath.empty() ? std::string("neutral") : o.lutPath) : json(nullptr)},
                 {"vignette", o.vignette ? json(o.vignetteStrength) : json(nullptr)}};
    {
        json coronas = json::array();
        uint64_t queried = 0, drawn = 0;
        for (const FrameStats::Corona& c : s.coronas) {
            queried += c.querySamples > 0;
            drawn += c.querySamples > 0 && c.visible > 0 && c.fade >= 1.0f / 1024.0f;
            coronas.push_back({{"light", scene.lights[c.light].name}, {"fade", c.fade}, {"visible", c.visible}, {"query_samples", c.querySamples}});
        }
        j["particles"] = {{"enabled", o.particles}, {"emitters", s.particles.emitters}, {"emitters_in_view", s.particles.emittersInView},
                          {"simulated", s.particles.simulated}, {"drawn", s.particles.drawn}, {"vertex_bytes", s.particles.vertexBytes}};
        j["coronas"] = {{"enabled", o.coronas}, {"count", s.coronas.size()}, {"queried", queried}, {"drawn", drawn}, {"lights", coronas}};
    }
    if (o.grain) {
        j["grain"] = {{"on", o.grainOn == RenderOptions::GrainOn::kSpu ? "spu" : "rsx"}, {"seed", o.grainSeed}, {"strength", o.grainStrength}};
        if (s.grain.spu)
            j["grain"]["spu"] = {{"tiles", s.grain.tiles}, {"rows_per_tile", s.grain.rowsPerTile}, {"spu_ms", s.grain.spuMs},
                                 {"wait_ms", s.grain.waitMs}, {"dma_bytes", s.grain.dmaBytes}};
    }
    if (s.reuseChecked)
        j["reuse_check"] = {{"blocks_checked", s.reuseClaimsChecked}, {"reads_checked", s.reuseReadsChecked},
                            {"violations", s.reuseViolations},
                            {"first_violation", s.firstViolation.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.firstViolation)},
                            {"inject", std::string(alloc::injectionName(o.inject))}};
    return j.dump(2);
}

}  // namespace cf::render
