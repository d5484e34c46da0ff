// The sun (docs/RENDERER.md "The sun"; the notes, "Sunlight is our global infinite light"): a
// sun-occlusion stencil mask, then per cascade its shadow map (its own SPU job) and one
// full-screen pass under depth bounds = the cascade's depth range, on the marked pixels only.
#include "passes/commands.h"

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;
namespace gcm = cmdbuf::gcm;
using cmdbuf::Method;

namespace {

// Per cascade (nearest first): map size, PCF taps, reduced MSAA, caster bias. The furthest
// cascade is unshadowed whatever its row says.
struct CascadeQuality {
    uint32_t mapSize, taps;
    bool reduced;
    float casterBias;
};
constexpr CascadeQuality kQuality[kMaxSunCascades] = {{1024, 12, false, 1.0f}, {1024, 8, false, 1.5f}, {512, 4, true, 2.0f}, {512, 4, true, 3.0f}};

}  // namespace

Bounds sunSceneBounds(const Scene& scene) {
    Bounds b;
    for (uint32_t oi = 0; oi < scene.objects.size(); ++oi) {
        const Object& o = scene.objects[oi];
        if (o.mesh < 0) continue;
        b.extend(scene.meshes[static_cast<size_t>(o.mesh)].bounds.transformed(scene.objectWorld(oi, 0.0)));
    }
    return b;
}

uint32_t sunCascadeMapSize(uint32_t cascade) { return kQuality[std::min(cascade, kMaxSunCascades - 1)].mapSize; }

bool sunEnabled(const Scene& scene, const RenderOptions& opt) {
    return opt.sun && scene.sun.intensity > 0.0f && glm::length(scene.sun.direction) > 0.0f;
}

SunPlan planSun(const PassContext& ctx, const Camera& camera, const FrameView& fv, double t, const Bounds& sceneBounds) {
    const Scene& scene = ctx.scene;
    const RenderOptions& opt = ctx.opt;
    SunPlan plan;
    plan.enabled = sunEnabled(scene, opt);
    if (!plan.enabled) return plan;
    plan.count = std::clamp(opt.sunCascades, 1u, kMaxSunCascades);
    const float znear = std::max(camera.znear, 1e-3f);
    plan.splits = cascadeSplits(plan.count, znear, std::max(opt.sunDistance, znear * 2.0f), opt.sunLambda);
    // The reference: every cascade on every pixel, each sample with all of its cascade's taps.
    plan.mask = opt.sunMask && !opt.reference;
    plan.depthBounds = opt.sunDepthBounds && !opt.reference;
    plan.casterCulling = opt.sunCasterCulling && !opt.reference;
    plan.allTaps = opt.reference;
    const float aspect = static_cast<float>(opt.width) / static_cast<float>(opt.height);
    // The cascades' boundaries on the 24-bit depth the depth bounds test compares (it rounds the
    // bounds to it): cascade i owns [B_i, B_i+1 − 1], so every stored depth has one cascade.
    constexpr double kDepthMax = 16777215.0;
    auto boundary = [&](float viewDepth) {
        const glm::vec4 c = fv.proj * glm::vec4(0, 0, -viewDepth, 1);
        return std::llround(std::clamp(c.z / c.w * 0.5 + 0.5, 0.0, 1.0) * kDepthMax);
    };
    for (uint32_t i = 0; i < plan.count; ++i) {
        SunCascadePlan& c = plan.cascades[i];
        const bool last = i + 1 == plan.count;
        c.shadowed = !last;
        c.taps = kQuality[i].taps;
        c.casterBias = kQuality[i].casterBias;
        c.reduced = opt.sunMsaa == RenderOptions::SunMsaa::kReduced || (opt.sunMsaa == RenderOptions::SunMsaa::kPerCascade && kQuality[i].reduced);
        if (opt.msaa == 1 || opt.reference) c.reduced = false;
        c.fit = fitCascade(camera, aspect, plan.splits[i], plan.splits[i + 1], scene.sun.direction, sceneBounds, kQuality[i].mapSize,
                           opt.sunStable);
        if (!c.shadowed) c.fit.zFar = std::numeric_limits<float>::infinity();
        // Window depth ranges that partition [0, 1]: each sample is lit by exactly one cascade.
        const long long lo = i == 0 ? 0 : boundary(plan.splits[i]);
        const long long hi = last ? static_cast<long long>(kDepthMax) : boundary(plan.splits[i + 1]) - 1;
        // Splits closer together than one depth step leave a cascade no depth of its own.
        c.empty = hi < lo;
        c.dbMin = static_cast<float>(static_cast<double>(lo) / kDepthMax);
        c.dbMax = static_cast<float>(static_cast<double>(std::max(lo, hi)) / kDepthMax);
    }
    plan.towardsSunView = glm::normalize(glm::mat3(fv.view) * scene.sun.direction);
    plan.intensity = scene.sun.intensityAt(t, opt.lightning);
    plan.radiance = scene.sun.color * plan.intensity;
    return plan;
}

Status writeSunMask(alloc::SubListWriter& w, const PassContext& ctx) {
    const RenderOptions& opt = ctx.opt;
    const Layout& L = ctx.res.layout;
    if (Status s = writeLightState(w, ctx); !s) return s;
    const uint32_t desc[6] = {kFpSunMask, 1, f2u(static_cast<float>(opt.width)), f2u(static_cast<float>(opt.height)),
                              f2u(static_cast<float>(L.sx)), f2u(static_cast<float>(L.sy))};
    constexpr uint32_t kConsumer = static_cast<uint32_t>(6 * gcm::kPutWords + gcm::kSetStencilFaceWords + kFullScreenTriangleWords);
    return w.embed(desc, kConsumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        return c.put(a::NV4097_SET_COLOR_MASK{}) && c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) &&
               c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
               c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) &&
               gcm::setStencilFace(c, {.func = gcm::CompareFunc::ALWAYS, .ref = kSunStencilBit, .funcMask = 0xFF, .writeMask = kSunStencilBit,
                                       .fail = gcm::StencilOp::KEEP, .zfail = gcm::StencilOp::KEEP, .zpass = gcm::StencilOp::REPLACE}) &&
               c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
               fullScreenTriangle(c, ctx.res.fullScreenVb);
    });
}

Status writeSunShadowMap(alloc::SubListWriter& w, const PassContext& ctx, const SunPlan& plan, uint32_t cascade, uint32_t mapOffset,
                         const FrameView& fv, double t, SunCasterCounts& counts) {
    const Scene& scene = ctx.scene;
    const FrameResources& res = ctx.res;
    const SunCascadePlan& cp = plan.cascades[cascade];
    const CascadeFit& fit = cp.fit;
    const uint32_t S = fit.mapSize;
    cmdbuf::CommandWriter& c = w.writer();
    // The map's depth is the vertex program's z in [0, 1] as is: the viewport's z range is −1 … 1.
    bool ok = c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0}) &&
              shadowMapTarget(c, mapOffset, S, kVpSunShadow, -1.0f, 1.0f);
    if (!ok) return w.result(ok);

    // The cascade's light box: its map's square across, from the scene's sun side to its far side.
    const float extent = fit.texel * static_cast<float>(S);
    const glm::vec3 forward = fit.axes[2];
    const float farSide = fit.depthMin + fit.depthRange;
    for (uint32_t oi = 0; oi < scene.objects.size(); ++oi) {
        const Object& o = scene.objects[oi];
        if (!o.castsShadows || o.mesh < 0) continue;
        const GpuMesh& gm = res.meshes[static_cast<size_t>(o.mesh)];
        if (gm.indexCount == 0) continue;
        ++counts.considered;
        const glm::mat4 world = scene.objectWorld(oi, t);
        const Bounds b = scene.meshes[static_cast<size_t>(o.mesh)].bounds.transformed(world);
        if (plan.casterCulling) {
            // Shadow-caster culling (the notes): in the cascade's light box; its shadow (the bounds
            // swept along the light to the scene's far side) reaching the camera's frustum; big
            // enough on screen and in the map (per-object thresholds, scaled by the cascade's bias).
            const glm::vec3 centre = b.center();
            const float r = b.radius();
            const float lx = glm::dot(fit.axes[0], centre) - fit.origin.x, ly = glm::dot(fit.axes[1], centre) - fit.origin.y;
            if (lx + r < 0 || lx - r > extent || ly + r < 0 || ly - r > extent) {
                ++counts.culledFrustum;
                continue;
            }
            Bounds swept = b;
            const float sweep = std::max(0.0f, farSide - glm::dot(forward, centre));
            swept.extend(b.transformed(glm::translate(glm::mat4(1.0f), forward * sweep)));
            if (!fv.frustum.visible(swept)) {
                ++counts.culledReach;
                continue;
            }
            const float dc = glm::length(centre - fv.eye);
            const float onScreen = dc > r ? 2.0f * std::asin(r / dc) : 3.14159265f;
            const float inMap = 2.0f * r / extent * fv.diagonalFov;  // a map-wide caster counts as the whole view
            if (onScreen < o.minScreenSize * cp.casterBias || inMap < o.minShadowMapSize * cp.casterBias) {
                ++counts.culledSize;
                continue;
            }
        }
        ++counts.drawn;
        std::vector<float> k;
        pushRows(k, world, 3);
        for (int i = 0; i < 2; ++i) k.insert(k.end(), {fit.axes[i].x, fit.axes[i].y, fit.axes[i].z, -fit.origin[i]});
        k.insert(k.end(), {forward.x, forward.y, forward.z, -fit.depthMin});
        k.insert(k.end(), {1.0f / fit.texel, 2.0f / static_cast<float>(S), 1.0f / fit.depthRange, 0.0f});
        ok = drawCaster(c, gm, k);
        if (!ok) return w.result(ok);
    }
    return {};
}

Status writeSunCascade(alloc::SubListWriter& w, const PassContext& ctx, const SunPlan& plan, uint32_t cascade, uint32_t mapOffset,
                       const FrameView& fv) {
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    const SunCascadePlan& cp = plan.cascades[cascade];
    // The sun.shadow layer: a second target, added to like RT0 (each sample has one cascade).
    const bool layer = res.layout.sunShadow != 0;
    if (Status s = writeLightState(w, ctx, res.layout.sunShadow); !s) return s;
    std::vector<float> k = {plan.towardsSunView.x, plan.towardsSunView.y, plan.towardsSunView.z, 0.0f,
                            plan.radiance.x,       plan.radiance.y,       plan.radiance.z,       0.0f,
                            cp.shadowed ? 1.0f : 0.0f, static_cast<float>(cp.taps), plan.allTaps ? 1.0f : 0.0f, 0.0f,
                            cp.dbMin, cp.dbMax, 0.0f, 0.0f};
    pushRows(k, fv.invProj);
    k.insert(k.end(), {static_cast<float>(opt.width), static_cast<float>(opt.height), static_cast<float>(res.layout.sx),
                       static_cast<float>(res.layout.sy)});
    pushRows(k, cp.fit.worldToClip() * glm::inverse(fv.view));
    // Depth bias: one and a half texels of the map's depth slope at 45°, in map depth units.
    const float bias = 1.5f * cp.fit.texel / cp.fit.depthRange;
    k.insert(k.end(), {bias, 1.5f / static_cast<float>(std::max(cp.fit.mapSize, 1u)), 0.0f, 0.0f});
    std::vector<uint32_t> desc = {cp.reduced ? kFpSunReduced : kFpSun, kSunFpConstants};
    for (float f : k) desc.push_back(f2u(f));
    const uint32_t consumer = static_cast<uint32_t>(7 * gcm::kPutWords + gcm::kSetStencilFaceWords +
                                                    (cp.shadowed ? gcm::kBindTexture2DWords + gcm::kPutWords : 0) + gcm::kPutWords +
                                                    kFullScreenTriangleWords + (layer ? 2 * gcm::kPutWords : 0));
    return w.embed(desc, consumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        bool ok = c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
                  c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
                  c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = plan.depthBounds}) &&
                  c.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = cp.dbMin}) && c.put(a::NV4097_SET_DEPTH_BOUNDS_MAX{.value = cp.dbMax}) &&
                  c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = plan.mask}) &&
                  gcm::setStencilFace(c, {.func = gcm::CompareFunc::EQUAL, .ref = kSunStencilBit, .funcMask = kSunStencilBit, .writeMask = 0,
                                          .fail = gcm::StencilOp::KEEP, .zfail = gcm::StencilOp::KEEP, .zpass = gcm::StencilOp::KEEP});
        if (cp.shadowed)
            ok = ok &&
                 bindTexture(c, 4, GpuTexture{mapOffset, cp.fit.mapSize, cp.fit.mapSize, 1}, true, gcm::TextureWrap::CLAMP_TO_EDGE,
                             gcm::TextureFormat::DEPTH24_D8) &&
                 c.put(a::NV4097_SET_TEXTURE_ADDRESS{.wrap_s = gcm::TextureWrap::CLAMP_TO_EDGE, .wrap_t = gcm::TextureWrap::CLAMP_TO_EDGE,
                                                     .wrap_r = gcm::TextureWrap::CLAMP_TO_EDGE, .zfunc = gcm::TextureZfunc::LEQUAL}, 4);
        if (layer) ok = ok && c.put(a::NV4097_SET_BLEND_ENABLE_MRT{.mrt1 = true});
        ok = ok && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
             fullScreenTriangle(c, res.fullScreenVb);
        // No MRT blending left behind for the next frame's G-buffer.
        return layer ? ok && c.put(a::NV4097_SET_BLEND_ENABLE_MRT{}) : ok;
    });
}

Status writeSunShadowClear(alloc::SubListWriter& w, const PassContext& ctx) {
    const Layout& L = ctx.res.layout;
    gcm::SurfaceDesc target = gbufferSurface(ctx.opt, L);
    target.target = gcm::SurfaceTarget::TARGET_0;
    target.colorOffset[0] = L.sunShadow;
    cmdbuf::CommandWriter& c = w.writer();
    return w.result(gcm::setRenderTarget(c, target) && c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
                    c.put(a::NV4097_SET_COLOR_CLEAR_VALUE::unpack(0)) && c.putRaw(Method::NV4097_CLEAR_SURFACE, 0, 0xF0));
}

}  // namespace cf::render
