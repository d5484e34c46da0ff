// The light volumes (docs/RENDERER.md "Lights"): per light a mode picked on the SPU, its stencil
// mark, occlusion query and conditional shading, and the Frankenstein light's stencil composition.
#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "passes/commands.h"
#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;
using cmdbuf::Method;

LightPlan planLight(const PassContext& ctx, uint32_t index, const FrameView& fv) {
    const Scene& scene = ctx.scene;
    const RenderOptions& opt = ctx.opt;
    const Light& l = scene.lights[index];
    const float range = std::max(l.range, 1e-3f);
    LightPlan plan;
    // The volume's bounding sphere (a point light's sphere; a cone's apex sphere, conservative);
    // the polygonal volume reaches a little beyond the range.
    plan.radius = range * 1.1f;
    Bounds b;
    b.extend(l.position - glm::vec3(plan.radius)), b.extend(l.position + glm::vec3(plan.radius));
    // Culled on the SPU (the job writes nothing) — except in the reference, which draws every light.
    if (!opt.reference && !fv.frustum.visible(b)) return plan;
    plan.viewCentre = glm::vec3(fv.view * glm::vec4(l.position, 1.0f));
    const float dist = glm::length(plan.viewCentre);
    // The camera inside the volume, or the volume through the near plane: one pass, no stencil.
    const bool inside = dist < plan.radius + fv.znear * 2.0f || -plan.viewCentre.z - plan.radius < fv.znear;
    plan.angular = dist > plan.radius ? 2.0f * std::asin(std::min(1.0f, plan.radius / dist)) : 3.14159265f;
    if (opt.reference) plan.mode = LightMode::kFullScreen;
    else if (inside) plan.mode = LightMode::kInside;
    else if (!opt.lightStencil || plan.angular < opt.smallLightFraction * fv.diagonalFov) plan.mode = LightMode::kDepthBoundsOnly;
    else plan.mode = LightMode::kStencil;
    // Shadows fade out with the light's angular size: full at twice the light's minimum, none
    // below it (the cheaper unshadowed program runs and no shadow map is rendered).
    if (shadowCandidate(scene, opt, index)) {
        const float size = plan.angular / fv.diagonalFov, m = std::max(l.minShadowSize, 1e-4f);
        plan.shadowStrength = std::clamp((size - m) / m, 0.0f, 1.0f);
        const float fov = 2.0f * std::min(l.outerCone, 1.45f) + 0.05f;
        const glm::vec3 dir = glm::normalize(l.direction);
        const glm::vec3 up = std::abs(dir.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        plan.shadowViewProj = glm::perspective(fov, 1.0f, std::max(0.05f, range * 0.02f), range) *
                              glm::lookAt(l.position, l.position + dir, up);
    }
    return plan;
}

// RT0 only, additive, the G-buffer's depth and stencil and its layers on units 0–3.
Status writeLightState(alloc::SubListWriter& w, const PassContext& ctx, uint32_t mrt1) {
    cmdbuf::CommandWriter& c = w.writer();
    gcm::SurfaceDesc target = gbufferSurface(ctx.opt, ctx.res.layout);
    target.target = mrt1 ? gcm::SurfaceTarget::TARGET_MRT1 : gcm::SurfaceTarget::TARGET_0;
    if (mrt1) target.colorOffset[1] = mrt1;
    return w.result(gcm::setRenderTarget(c, target) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
                    gcm::setBlend(c, {.enable = true, .srcRgb = gcm::BlendFactor::ONE, .srcAlpha = gcm::BlendFactor::ONE,
                                      .dstRgb = gcm::BlendFactor::ONE, .dstAlpha = gcm::BlendFactor::ONE}) &&
                    bindGBuffer(c, ctx.opt, ctx.res.layout));
}

Status writeLight(alloc::SubListWriter& w, const PassContext& ctx, uint32_t index, const FrameView& fv, LightPart part) {
    const Scene& scene = ctx.scene;
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    const Light& l = scene.lights[index];
    // Spot lights: the cone volume. A Frankenstein light also lights outside its cone (as a point
    // light), so its volume is the sphere.
    const bool spot = l.type == LightType::kSpot;
    const float range = std::max(l.range, 1e-3f);
    const LightPlan plan = planLight(ctx, index, fv);
    const LightMode mode = plan.mode;
    if (mode == LightMode::kCulled) return {};
    const glm::vec3 cv = plan.viewCentre;
    const float radius = plan.radius;
    const bool shadowed = plan.shadowStrength > 0.0f;
    const bool shading = part != LightPart::kBeforeShade;
    const bool beforeShade = part != LightPart::kShade;
    if (!shading && (mode == LightMode::kInside || mode == LightMode::kFullScreen)) return {};  // one pass, in the shade part

    // The program descriptor: the light in view space, the inverse projection, the shadow map.
    const bool frankenstein = l.type == LightType::kFrankenstein;
    std::vector<uint32_t> desc, pointDesc;
    if (shading) {
        const glm::vec3 pv = glm::vec3(fv.view * glm::vec4(l.position, 1.0f));
        const glm::vec3 dv = glm::normalize(glm::mat3(fv.view) * l.direction);
        const glm::vec3 radiance = l.color * l.intensity;
        const float cosOuter = std::cos(std::min(l.outerCone, 1.45f)), cosInner = std::cos(std::min(l.innerCone, l.outerCone));
        std::vector<float> k = {pv.x, pv.y, pv.z, range, radiance.x, radiance.y, radiance.z, 0.0f,
                                dv.x, dv.y, dv.z, cosOuter, cosInner, 0.0f, 0.0f, 0.0f};
        pushRows(k, fv.invProj);
        k.insert(k.end(), {static_cast<float>(opt.width), static_cast<float>(opt.height), static_cast<float>(res.layout.sx),
                           static_cast<float>(res.layout.sy)});
        if (frankenstein) {
            // The point part (outside the cone, unshadowed) has its own descriptor.
            pointDesc = {kFpLightFrankenstein, kLightFpConstants};
            for (float f : k) pointDesc.push_back(f2u(f));
        }
        // The light (a Frankenstein light's cone part is a spot).
        uint32_t program = l.type == LightType::kPoint ? kFpLightPoint : kFpLightSpot;
        if (shadowed) {
            program = kFpLightSpotShadowed;
            pushRows(k, plan.shadowViewProj * glm::inverse(fv.view));
            k.insert(k.end(), {plan.shadowStrength, l.depthBias, 2.0f / static_cast<float>(kShadowMapSize), opt.reference ? 1.0f : 0.0f});
        }
        desc = {program, shadowed ? kShadowedLightFpConstants : kLightFpConstants};
        for (float f : k) desc.push_back(f2u(f));
    }
    // The volumes: a sphere of the range; a cone of the range along the light's axis (the outer
    // angle; a Frankenstein light also uses its inner cone for the stencil composition).
    auto coneModel = [&](float angle) {
        const float r = range * std::tan(std::min(angle, 1.45f));  // the cone's base radius
        const glm::vec3 z = -glm::normalize(l.direction);
        const glm::vec3 up = std::abs(z.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        const glm::vec3 x = glm::normalize(glm::cross(up, z)), y = glm::cross(z, x);
        return glm::mat4(glm::vec4(x * r, 0), glm::vec4(y * r, 0), glm::vec4(z * range, 0), glm::vec4(l.position, 1));
    };
    const glm::mat4 sphereModel = glm::translate(glm::mat4(1.0f), l.position) * glm::scale(glm::mat4(1.0f), glm::vec3(range));
    enum class Volume { kSphere, kCone, kInnerCone };
    uint32_t count = 0;
    // Depth bounds: the volume's nearest and furthest view depth, as window depth.
    auto windowDepth = [&](float viewZ) {
        const glm::vec4 c = fv.proj * glm::vec4(0, 0, viewZ, 1);
        return std::clamp(c.z / c.w * 0.5f + 0.5f, 0.0f, 1.0f);
    };
    const float zNear = -cv.z - radius, zFar = -cv.z + radius;
    const float dbMin = zNear <= fv.znear ? 0.0f : windowDepth(-zNear);
    const float dbMax = windowDepth(-std::max(zFar, fv.znear * 1.001f));
    const bool depthBounds = opt.lightDepthBounds && mode != LightMode::kFullScreen;
    const bool query = opt.lightQueries && (mode == LightMode::kStencil || mode == LightMode::kDepthBoundsOnly);
    const uint32_t report = (kFirstLightReport + index) * gpu::kReportStride;

    // The light's commands, written by `commands` with the descriptors at `io` / `ioPoint`. Their
    // word count depends only on the plan, so a dry run into a scratch chunk measures it exactly;
    // the descriptors are then embedded with that many words reserved for the commands that read
    // them (SubListWriter::embed).
    auto commands = [&](cmdbuf::CommandWriter& c, uint32_t io, uint32_t ioPoint) -> bool {
        auto volume = [&](uint32_t cullFace, uint32_t depthFunc) {
            return c.put(a::NV4097_SET_CULL_FACE{.face = cullFace}) && c.put(a::NV4097_SET_DEPTH_FUNC{.func = depthFunc}) &&
                   gcm::drawIndexed(c, gcm::Primitive::TRIANGLES, 0, count);
        };
        auto colorWrites = [&](bool on) {
            return c.put(a::NV4097_SET_COLOR_MASK{.b = on, .g = on, .r = on, .a = on});
        };
        auto stencil = [&](bool enable, uint32_t func, uint32_t zpass, uint32_t zfail, uint32_t ref = 1, uint32_t funcMask = 0xFF,
                           uint32_t writeMask = 0xFF) {
            return c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = enable}) &&
                   gcm::setStencilFace(c, {.func = func, .ref = ref, .funcMask = funcMask, .writeMask = writeMask, .zfail = zfail, .zpass = zpass});
        };
        bool ok = c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = depthBounds}) &&
                  c.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = dbMin}) && c.put(a::NV4097_SET_DEPTH_BOUNDS_MAX{.value = dbMax});
        if (shadowed && shading) {
            gcm::TextureDesc shadowMap = textureDesc(GpuTexture{res.shadowMaps[index], kShadowMapSize, kShadowMapSize, 1}, true,
                                                     gcm::TextureWrap::CLAMP_TO_EDGE, gcm::TextureFormat::DEPTH24_D8);
            shadowMap.zfunc = gcm::TextureZfunc::LEQUAL;  // the hardware depth compare
            ok = ok && gcm::bindTexture2D(c, 4, shadowMap);
        }
        if (mode == LightMode::kFullScreen) {
            ok = ok && stencil(false, gcm::CompareFunc::ALWAYS, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP) &&
                 c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
                 colorWrites(true);
            if (frankenstein)
                ok = ok && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = ioPoint}) &&
                     fullScreenTriangle(c, res.fullScreenVb);
            return ok && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
                   fullScreenTriangle(c, res.fullScreenVb);
        }
        auto bindVolume = [&](Volume v) {
            const bool isCone = v != Volume::kSphere;
            std::vector<float> mvp;
            pushRows(mvp, fv.viewProj * (isCone ? coneModel(v == Volume::kCone ? l.outerCone : l.innerCone) : sphereModel));
            count = isCone ? res.coneIndices : res.sphereIndices;
            return gcm::setTransformConstants(c, 0, std::span<const float>(mvp)) &&
                   c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = isCone ? res.coneVb : res.sphereVb}, 0) &&
                   c.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = isCone ? res.coneIb : res.sphereIb});
        };
        // The light's own volume (a Frankenstein light's first one is its sphere).
        const Volume own = spot ? Volume::kCone : Volume::kSphere;
        ok = ok && c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = true}) &&
             c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{kVpLightVolume}) &&
             c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = 12}, 0);
        for (uint32_t i = 1; i <= kAttrBaked; ++i)
            ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, i);
        ok = ok && c.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U32}) && bindVolume(own);
        if (mode == LightMode::kInside) {
            // Back faces with GEQUAL: the pixels in front of the volume's far boundary. A Frankenstein
            // light: its point part in the sphere, then its spot part in the cone.
            ok = ok && stencil(false, gcm::CompareFunc::ALWAYS, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP) && colorWrites(true);
            if (frankenstein)
                ok = ok && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = ioPoint}) &&
                     volume(gcm::CullFace::FRONT, gcm::CompareFunc::GEQUAL) && bindVolume(Volume::kCone);
            return ok && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
                   volume(gcm::CullFace::FRONT, gcm::CompareFunc::GEQUAL);
        }
        if (mode == LightMode::kStencil && beforeShade) {
            // Mark: back faces GEQUAL write 1 where they pass (0 where not), no colour, null program.
            ok = ok && colorWrites(false) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) /* the null program */ &&
                 stencil(true, gcm::CompareFunc::ALWAYS, gcm::StencilOp::REPLACE, gcm::StencilOp::ZERO) &&
                 volume(gcm::CullFace::FRONT, gcm::CompareFunc::GEQUAL);
        }
        const bool useStencil = mode == LightMode::kStencil;
        // Front faces LEQUAL (+ stencil = 1). The query pass clears the marks that fail the depth
        // test; the shade pass the ones that pass, so the stencil is 0 again after every light.
        if (query && beforeShade) {
            ok = ok && colorWrites(false) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) /* the null program */ &&
                 stencil(useStencil, gcm::CompareFunc::EQUAL, gcm::StencilOp::KEEP, gcm::StencilOp::ZERO) &&
                 c.put(a::NV4097_CLEAR_REPORT_VALUE{.type = gcm::ReportType::ZPASS_PIXEL_CNT}) &&
                 c.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = true}) && volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) &&
                 c.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = false}) &&
                 c.put(a::NV4097_GET_REPORT{.offset = report, .type = gcm::ReportType::ZPASS_PIXEL_CNT});
        }
        if (!shading) return ok;
        if (query) ok = ok && c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = report});
        if (frankenstein && useStencil) {
            // The notes' stencil composition. Bit 0 marks the sphere (above); bit 1 marks the inner
            // cone (back faces GEQUAL set it, front faces clear it where they fail LEQUAL), where the
            // point part is zero. The point part shades the sphere outside the inner cone, the spot
            // part (shadowed) the cone; a last pass clears both bits.
            ok = ok && colorWrites(false) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) && bindVolume(Volume::kInnerCone) &&
                 stencil(true, gcm::CompareFunc::EQUAL, gcm::StencilOp::REPLACE, gcm::StencilOp::KEEP, 3, 1, 2) &&
                 volume(gcm::CullFace::FRONT, gcm::CompareFunc::GEQUAL) &&
                 stencil(true, gcm::CompareFunc::EQUAL, gcm::StencilOp::KEEP, gcm::StencilOp::ZERO, 3, 1, 2) &&
                 volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) && colorWrites(true) && bindVolume(Volume::kSphere) &&
                 c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = ioPoint}) &&
                 stencil(true, gcm::CompareFunc::EQUAL, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP, 1, 3, 0) &&
                 volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) && bindVolume(Volume::kCone) &&
                 c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
                 stencil(true, gcm::CompareFunc::EQUAL, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP, 1, 1, 0) &&
                 volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) && colorWrites(false) && bindVolume(Volume::kSphere) &&
                 c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) &&
                 stencil(true, gcm::CompareFunc::ALWAYS, gcm::StencilOp::ZERO, gcm::StencilOp::ZERO, 0, 0xFF, 3) &&
                 volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL);
        } else {
            if (frankenstein)  // without stencil: the point part in the sphere, then the spot part in the cone
                ok = ok && colorWrites(true) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = ioPoint}) &&
                     stencil(false, gcm::CompareFunc::ALWAYS, gcm::StencilOp::KEEP, gcm::StencilOp::KEEP) &&
                     volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL) && bindVolume(Volume::kCone);
            ok = ok && colorWrites(true) && c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
                 stencil(useStencil, gcm::CompareFunc::EQUAL, gcm::StencilOp::ZERO, gcm::StencilOp::ZERO) &&
                 volume(gcm::CullFace::BACK, gcm::CompareFunc::LEQUAL);
        }
        if (query) ok = ok && c.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0});
        return ok;
    };
    if (!shading) return w.result(commands(w.writer(), 0, 0));  // no descriptors: the commands chain freely
    std::vector<uint32_t> scratch(w.lastChunk().words);
    cmdbuf::CommandWriter dry(scratch);
    if (!commands(dry, 0, 0))
        return Error{"a block is too small", "command memory", "a light's commands do not fit in a block", ExitCode::kUsage};
    const uint32_t words = static_cast<uint32_t>(dry.size());
    // A Frankenstein light's point descriptor goes first, its spot descriptor right after it.
    std::vector<uint32_t> data = pointDesc;
    data.insert(data.end(), desc.begin(), desc.end());
    return w.embed(data, words, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        return commands(c, io + 4 * static_cast<uint32_t>(pointDesc.size()), io);
    });
}

}  // namespace cf::render
