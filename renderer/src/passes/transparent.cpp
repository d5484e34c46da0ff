// The forward pass's transparent objects (docs/RENDERER.md "Forward pass: transparency"): one SPU
// job culls the transparent objects, sorts the visible ones back to front, picks each one's
// uber-lights and draws them into RT0 per sample, over the lit G-buffer, with its depth.
#include <algorithm>
#include <cmath>

#include "passes/commands.h"
#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;

bool hasTransparent(const Scene& scene) {
    for (size_t i = 0; i < scene.objects.size(); ++i)
        if (scene.transparent(i)) return true;
    return false;
}

std::vector<UberLight> chooseUberLights(const PassContext& ctx, const Bounds& b, const SunPlan& sun) {
    const Scene& scene = ctx.scene;
    std::vector<UberLight> all;
    // A light's influence on the object: its radiance at the nearest point of the object's bounds,
    // with the lights' own falloff (passes/lights.cpp: (1 − d²/r²)², 0 beyond the range). A spot
    // whose cone misses the bounds' sphere entirely is left out; the cone's profile is not scored
    // otherwise. The sun: its radiance, everywhere.
    const glm::vec3 centre = b.center();
    const float radius = b.radius();
    if (ctx.opt.lights)
        for (uint32_t i = 0; i < scene.lights.size(); ++i) {
            const Light& l = scene.lights[i];
            const float range = std::max(l.range, 1e-3f);
            const glm::vec3 q = glm::clamp(l.position, b.min, b.max);
            const glm::vec3 d = q - l.position;
            const float d2 = glm::dot(d, d);
            if (d2 >= range * range) continue;
            if (l.type == LightType::kSpot) {
                const glm::vec3 toCentre = centre - l.position;
                const float dc = glm::length(toCentre);
                if (dc > radius && glm::length(l.direction) > 0.0f) {
                    const float angle = std::acos(std::clamp(glm::dot(toCentre / dc, glm::normalize(l.direction)), -1.0f, 1.0f));
                    if (angle - std::asin(radius / dc) > std::min(l.outerCone, 1.45f)) continue;  // the cone misses the sphere
                }
            }
            const float f = 1.0f - d2 / (range * range);
            const float score = l.intensity * glm::dot(l.color, glm::vec3(0.2126f, 0.7152f, 0.0722f)) * f * f;
            if (score > 0.0f) all.push_back({score, i});
        }
    if (sun.enabled) {
        const float score = glm::dot(sun.radiance, glm::vec3(0.2126f, 0.7152f, 0.0722f));
        if (score > 0.0f) all.push_back({score, UberLight::kSun});
    }
    // The most influential first; equal scores by index (the sun last), so the choice is the same
    // on every run.
    std::sort(all.begin(), all.end(), [](const UberLight& x, const UberLight& y) {
        return x.score != y.score ? x.score > y.score : x.index < y.index;
    });
    if (all.size() > kMaxUberLights) all.resize(kMaxUberLights);
    return all;
}

Status writeTransparent(alloc::SubListWriter& w, const PassContext& ctx, const FrameView& fv, const SunPlan& sun, double t,
                        TransparentCounts& counts) {
    const Scene& scene = ctx.scene;
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    // Cull, then sort back to front by the view depth of the bounds' centre; equal depths by
    // object index, so the order (and the blend) never depends on how the sort was reached.
    struct Entry {
        float depth;
        uint32_t object;
        Bounds bounds;
    };
    std::vector<Entry> order;
    for (uint32_t oi = 0; oi < scene.objects.size(); ++oi) {
        if (!scene.transparent(oi)) continue;
        const Object& o = scene.objects[oi];
        const GpuMesh& gm = res.meshes[static_cast<size_t>(o.mesh)];
        if (gm.indexCount == 0) continue;
        const Bounds b = scene.meshes[static_cast<size_t>(o.mesh)].bounds.transformed(scene.objectWorld(oi, t));
        if (!fv.frustum.visible(b)) continue;
        order.push_back({-(fv.view * glm::vec4(b.center(), 1.0f)).z, oi, b});
    }
    std::sort(order.begin(), order.end(), [](const Entry& x, const Entry& y) {
        return x.depth != y.depth ? x.depth > y.depth : x.object < y.object;
    });

    // RT0 alone with the G-buffer's depth and stencil (the same MSAA surface: every sample tested
    // against its own depth and blended on its own), depth test LEQUAL without writes. Every
    // state the draws rely on is set: the lights and the sun leave stencil, depth bounds, cull
    // face, blend and conditional rendering as they needed them.
    cmdbuf::CommandWriter& cw = w.writer();
    gcm::SurfaceDesc target = gbufferSurface(opt, res.layout);
    target.target = gcm::SurfaceTarget::TARGET_0;
    const bool ok = gcm::setRenderTarget(cw, target) && cw.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
                    cw.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
                    cw.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LEQUAL}) && cw.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
                    cw.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
                    cw.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
                    cw.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0}) &&
                    cw.put(a::NV4097_SET_CULL_FACE{.face = gcm::CullFace::BACK});
    if (!ok) return w.result(false);

    // The two draws' blends: the cover scales RT0 by 1 − coverage, the lit draw adds.
    const gcm::BlendDesc cover{.enable = true, .srcRgb = gcm::BlendFactor::ZERO, .srcAlpha = gcm::BlendFactor::ZERO,
                               .dstRgb = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA, .dstAlpha = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA};
    const gcm::BlendDesc add{.enable = true, .srcRgb = gcm::BlendFactor::ONE, .srcAlpha = gcm::BlendFactor::ONE,
                             .dstRgb = gcm::BlendFactor::ONE, .dstAlpha = gcm::BlendFactor::ONE};
    std::vector<float> consts;
    uint64_t drawn = 0, uberLights = 0;
    for (const Entry& e : order) {
        const uint32_t oi = e.object;
        const Object& o = scene.objects[oi];
        const Mesh& mesh = scene.meshes[static_cast<size_t>(o.mesh)];
        const GpuMesh& gm = res.meshes[static_cast<size_t>(o.mesh)];
        const Material& mat = scene.materials[static_cast<size_t>(mesh.material)];
        const glm::mat4 world = scene.objectWorld(oi, t);
        const glm::mat4 modelView = fv.view * world;
        const bool dynamic = o.dynamic;
        const bool baked = !dynamic && res.baked[oi];

        consts.assign(size_t{kForwardConstants} * 4, 0.0f);
        std::vector<float> rows;
        pushRows(rows, fv.viewProj * world);
        pushRows(rows, fv.viewProj * world);  // the previous MVP: unused (no motion vectors here)
        pushRows3(rows, glm::transpose(glm::inverse(glm::mat3(modelView))));
        float sunVisibility = 1.0f;
        if (dynamic) {
            const SH9 sh = scene.probeLight(oi, world, &sunVisibility);
            for (const glm::vec3& c : sh) rows.insert(rows.end(), {c.x, c.y, c.z, 0.0f});
            pushRows3(rows, glm::transpose(glm::inverse(glm::mat3(world))));
            rows.insert(rows.end(), {sunVisibility, 0.0f, 0.0f, 0.0f});
        }
        std::copy(rows.begin(), rows.end(), consts.begin());
        std::vector<float> mv;
        pushRows(mv, modelView, 3);
        std::copy(mv.begin(), mv.end(), consts.begin() + kCModelView * 4);

        // The uber-lights, chosen here on the SPU at the object's bounds, in view space.
        const std::vector<UberLight> chosen = chooseUberLights(ctx, e.bounds, sun);
        float fp[kTransparentFpConstants * 4] = {
            mat.albedo.x, mat.albedo.y, mat.albedo.z, mat.alpha,
            mat.emissive.x, mat.emissive.y, mat.emissive.z, mat.albedoTexture >= 0 ? 1.0f : 0.0f,
            scene.ambient.x, scene.ambient.y, scene.ambient.z, static_cast<float>(chosen.size()),
            std::clamp(std::log2(std::max(mat.specPower, 1.0f)) / kSpecPowerLog2Range, 0.0f, 1.0f), std::clamp(mat.specIntensity, 0.0f, 1.0f), 0.0f, 0.0f};
        for (size_t i = 0; i < chosen.size(); ++i) {
            float* u = fp + 16 + 12 * i;
            if (chosen[i].index == UberLight::kSun) {
                const glm::vec3 d = sun.towardsSunView, r = sun.radiance;
                const float v[12] = {d.x, d.y, d.z, 0.0f, r.x, r.y, r.z, -1.0f, 0.0f, 0.0f, 0.0f, -2.0f};
                std::copy(std::begin(v), std::end(v), u);
                continue;
            }
            const Light& l = scene.lights[chosen[i].index];
            const glm::vec3 pv = glm::vec3(fv.view * glm::vec4(l.position, 1.0f));
            const glm::vec3 r = l.color * l.intensity;
            // A spot's cone; a point light and a Frankenstein light (which lights outside its cone
            // too) light all round.
            const bool spot = l.type == LightType::kSpot;
            const glm::vec3 dv = spot ? glm::normalize(glm::mat3(fv.view) * l.direction) : glm::vec3(0.0f);
            const float cosOuter = spot ? std::cos(std::min(l.outerCone, 1.45f)) : -2.0f;
            const float cosInner = spot ? std::cos(std::min(l.innerCone, l.outerCone)) : -1.0f;
            const float v[12] = {pv.x, pv.y, pv.z, std::max(l.range, 1e-3f), r.x, r.y, r.z, cosInner, dv.x, dv.y, dv.z, cosOuter};
            std::copy(std::begin(v), std::end(v), u);
        }
        uint32_t desc[2 + kTransparentFpConstants * 4];
        desc[0] = kFpTransparent;
        desc[1] = kTransparentFpConstants;
        for (size_t i = 0; i < std::size(fp); ++i) desc[2 + i] = f2u(fp[i]);
        uint32_t coverDesc[2 + 2 * 4];
        coverDesc[0] = kFpTransparentCover;
        coverDesc[1] = 2;
        for (size_t i = 0; i < 8; ++i) coverDesc[2 + i] = f2u(fp[i]);

        const bool bindAlbedo = mat.albedoTexture >= 0;
        const size_t stateWords = gcm::kPutWords * (1 + 7 + (baked ? 2 : 1) + 3) + gcm::kSetBlendWords +
                                  gcm::transformConstantWords(consts.size()) + (bindAlbedo ? gcm::kBindTexture2DWords : 0);
        auto writeState = [&](const gcm::BlendDesc& blend) {
            return [&, blend](cmdbuf::CommandWriter& c) {
                bool ok2 = c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{dynamic ? kVpForwardDynamic : kVpForwardStatic}) &&
                           gcm::setTransformConstants(c, 0, std::span<const float>(consts));
                const uint32_t vb = gm.vertices;
                ok2 = ok2 && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kMeshVertexStride}, kAttrPosition) &&
                      c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb}, kAttrPosition) &&
                      c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kMeshVertexStride}, kAttrNormal) &&
                      c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb + 12}, kAttrNormal) &&
                      c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 2, .stride = kMeshVertexStride}, kAttrUv) &&
                      c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb + 24}, kAttrUv) &&
                      c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, kAttrTangent);
                if (baked)
                    ok2 = ok2 && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 4, .stride = 16}, kAttrBaked) &&
                          c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = res.baked[oi]}, kAttrBaked);
                else
                    ok2 = ok2 && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, kAttrBaked);
                if (bindAlbedo) ok2 = ok2 && bindTexture(c, 0, res.textures[static_cast<size_t>(mat.albedoTexture)], true, gcm::TextureWrap::WRAP);
                ok2 = ok2 && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = !mat.doubleSided}) && gcm::setBlend(c, blend) &&
                      c.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = gm.indices}) &&
                      c.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U32});
                return ok2;
            };
        };
        // Cover, then light, each over the whole object: where the object overlaps itself (a
        // two-sided or concave mesh) both layers are covered before either adds its light, which
        // differs from blending them one over the other by the nearer layer's coverage × light.
        // The lit draw reuses the cover's constants, arrays, texture and culling: only the blend
        // and the program change.
        if (Status s = drawIndexedWithProgram(w, coverDesc, gm.indexCount, static_cast<uint32_t>(stateWords), writeState(cover)); !s) return s;
        const auto blendOnly = [&](cmdbuf::CommandWriter& c) { return gcm::setBlend(c, add); };
        if (Status s = drawIndexedWithProgram(w, desc, gm.indexCount, static_cast<uint32_t>(gcm::kSetBlendWords), blendOnly); !s) return s;
        ++drawn;
        uberLights += chosen.size();
    }
    counts.objects = drawn;
    counts.uberLights = uberLights;
    return {};
}

}  // namespace cf::render
