// The shadow maps of shadow-casting spot and Frankenstein lights (docs/RENDERER.md "Shadows"):
// one job per light between its query and its shading, conditional on the query.
#include "passes/commands.h"

#include <glm/gtc/matrix_transform.hpp>

#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;
using cmdbuf::Method;

Status writeShadowMap(alloc::SubListWriter& w, const PassContext& ctx, uint32_t index, const FrameView& fv, double t,
                      uint64_t& casters) {
    const Scene& scene = ctx.scene;
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    const LightPlan plan = planLight(ctx, index, fv);
    if (plan.mode == LightMode::kCulled || plan.shadowStrength <= 0.0f) return {};  // no shadow map this frame
    const Light& l = scene.lights[index];
    const bool query = opt.lightQueries && (plan.mode == LightMode::kStencil || plan.mode == LightMode::kDepthBoundsOnly);
    const uint32_t report = (kFirstLightReport + index) * gpu::kReportStride;
    cmdbuf::CommandWriter& c = w.writer();
    // Under conditional rendering on the light's query: an invisible light renders no shadow map
    // (its clear is skipped too), with no read-back by the CPU.
    bool ok = !query || c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = report});
    ok = ok && shadowMapTarget(c, res.shadowMaps[index], kShadowMapSize, kVpLightVolume);
    if (!ok) return w.result(ok);
    // Shadow-caster culling (the notes): an object casts only if it is in the light's frustum and
    // its shadow can fall into the camera's (its bounds swept away from the light to the range),
    // and only if it is big enough on screen and in the shadow map (per-object thresholds, scaled
    // by the light's bias).
    const Frustum lightFrustum = Frustum::from(plan.shadowViewProj, false);
    const float shadowFov = 2.0f * std::min(l.outerCone, 1.45f) + 0.05f;
    for (uint32_t oi = 0; oi < scene.objects.size(); ++oi) {
        const Object& o = scene.objects[oi];
        if (!o.castsShadows || o.mesh < 0) continue;
        const GpuMesh& gm = res.meshes[static_cast<size_t>(o.mesh)];
        if (gm.indexCount == 0) continue;
        const glm::mat4 world = scene.objectWorld(oi, t);
        const Bounds b = scene.meshes[static_cast<size_t>(o.mesh)].bounds.transformed(world);
        if (!lightFrustum.visible(b)) continue;
        const glm::vec3 centre = b.center();
        const float r = b.radius();
        const glm::vec3 away = centre - l.position;
        const float dl = glm::length(away);
        Bounds swept = b;
        if (dl > 1e-4f) swept.extend(b.transformed(glm::translate(glm::mat4(1.0f), away / dl * std::max(0.0f, l.range - dl))));
        if (!fv.frustum.visible(swept)) continue;
        const float dc = glm::length(centre - fv.eye);
        const float onScreen = dc > r ? 2.0f * std::asin(r / dc) : 3.14159265f;
        const float inMap = (dl > r ? 2.0f * std::asin(r / dl) : 3.14159265f) * (fv.diagonalFov / shadowFov);
        if (onScreen < o.minScreenSize * l.casterBias || inMap < o.minShadowMapSize * l.casterBias) continue;
        ++casters;
        std::vector<float> mvp;
        pushRows(mvp, plan.shadowViewProj * world);
        ok = drawCaster(c, gm, mvp);
        if (!ok) return w.result(ok);
    }
    return w.result(c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0}));
}

}  // namespace cf::render
