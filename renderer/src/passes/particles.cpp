// The forward pass's particles (docs/RENDERER.md "Forward pass: particles and coronas"): one job
// per emitter in view simulates its particles (closed form in the seed and the scene time:
// particles.h), lights each quad's corners, sorts the quads back to front and draws them into
// RT0's samples over the G-buffer's depth (test on, write off). The vertices are per-frame data:
// embedded in the chunk of the draw that reads them, as the program descriptors are, so the
// block's fence frees them only after that draw.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "particles.h"
#include "passes/commands.h"
#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;

namespace {

// Of a light's radiance, what reaches a particle's camera-facing side on average (no normal: the
// mean of the cosine over the sphere of directions, 1/4, doubled for the forward scattering of
// smoke and dust towards the viewer).
constexpr float kParticleScatter = 0.5f;
constexpr uint32_t kParticleLights = 4;  // the nearest lights that light an emitter

struct ParticleLight {
    glm::vec3 position, axis, radiance;
    float range, cosOuter, cosInner;
    bool spot;
};

float smooth(float e0, float e1, float x) {
    const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}

// The lights that reach the emitter's box, the most influential at its centre first (ties by index).
std::vector<ParticleLight> emitterLights(const PassContext& ctx, const Emitter& e) {
    if (!ctx.opt.lights) return {};
    const Bounds b = emitterBounds(e);
    const glm::vec3 c = b.center();
    const float reach = b.radius();
    std::vector<std::pair<float, uint32_t>> ranked;
    for (uint32_t i = 0; i < ctx.scene.lights.size(); ++i) {
        const Light& l = ctx.scene.lights[i];
        const float d = glm::length(l.position - c);
        if (d >= l.range + reach) continue;
        const float f = std::max(0.0f, 1.0f - d * d / (l.range * l.range));
        ranked.emplace_back(-(l.intensity * (f * f + 1e-3f)), i);
    }
    std::sort(ranked.begin(), ranked.end());
    std::vector<ParticleLight> out;
    for (size_t k = 0; k < ranked.size() && k < kParticleLights; ++k) {
        const Light& l = ctx.scene.lights[ranked[k].second];
        out.push_back({l.position, glm::normalize(l.direction), l.color * l.intensity, std::max(l.range, 1e-3f),
                       std::cos(std::min(l.outerCone, 1.45f)), std::cos(std::min(l.innerCone, l.outerCone)),
                       l.type == LightType::kSpot});
    }
    return out;
}

}  // namespace

std::vector<uint32_t> particleEmitterOrder(const PassContext& ctx, const FrameView& fv) {
    std::vector<std::pair<float, uint32_t>> order;
    if (!ctx.opt.particles) return {};
    for (uint32_t i = 0; i < ctx.scene.emitters.size(); ++i) {
        const Bounds b = emitterBounds(ctx.scene.emitters[i]);
        if (!fv.frustum.visible(b)) continue;
        const glm::vec3 c = glm::vec3(fv.view * glm::vec4(ctx.scene.emitters[i].position, 1.0f));
        order.emplace_back(c.z, i);  // view z: most negative = furthest
    }
    std::sort(order.begin(), order.end());
    std::vector<uint32_t> out;
    for (const auto& [z, i] : order) out.push_back(i);
    return out;
}

Status writeParticles(alloc::SubListWriter& w, const PassContext& ctx, uint32_t index, const FrameView& fv, double t,
                      ParticleCounts& counts) {
    const Scene& scene = ctx.scene;
    const RenderOptions& opt = ctx.opt;
    const Emitter& e = scene.emitters[index];
    const std::vector<Particle> all = simulateEmitter(e, t);
    counts.simulated.fetch_add(all.size(), std::memory_order_relaxed);

    // In view, furthest first (view z ascending; ties by birth).
    std::vector<std::pair<float, uint32_t>> order;
    for (uint32_t i = 0; i < all.size(); ++i) {
        Bounds b;
        b.extend(all[i].position - glm::vec3(all[i].radius)), b.extend(all[i].position + glm::vec3(all[i].radius));
        if (!fv.frustum.visible(b)) continue;
        order.emplace_back((fv.view * glm::vec4(all[i].position, 1.0f)).z, i);
    }
    std::sort(order.begin(), order.end());
    if (order.empty()) return {};
    counts.drawn.fetch_add(order.size(), std::memory_order_relaxed);

    // Lighting, per vertex: the probe grid's irradiance towards the camera (as the G-buffer's
    // baked light: albedo · E / π, plus the scene's ambient), the sun at the probes' baked sun
    // visibility and the nearest lights with the light programs' falloff, each scaled by
    // kParticleScatter. Sparks emit their colour and are not lit.
    const bool emissive = e.kind == EmitterKind::kSparks;
    const std::vector<ParticleLight> lights = emissive ? std::vector<ParticleLight>{} : emitterLights(ctx, e);
    const bool sun = sunEnabled(scene, opt);
    const glm::vec3 sunRadiance = scene.sun.color * scene.sun.intensityAt(t, opt.lightning);
    const bool probes = !scene.probes.sh.empty();
    auto radianceAt = [&](const glm::vec3& x) {
        if (emissive) return e.color;
        float sunVis = 1.0f;
        glm::vec3 E(0.0f);
        if (probes) E = shIrradiance(scene.probes.sample(x, &sunVis), glm::normalize(fv.eye - x));
        glm::vec3 light = E * (1.0f / 3.14159265f) + scene.ambient;
        if (sun) light += sunRadiance * (sunVis * kParticleScatter);
        for (const ParticleLight& l : lights) {
            const glm::vec3 L = l.position - x;
            const float d2 = glm::dot(L, L);
            if (d2 >= l.range * l.range) continue;
            const float f = 1.0f - d2 / (l.range * l.range);
            float atten = f * f;
            if (l.spot && d2 > 0.0f) atten *= smooth(l.cosOuter, l.cosInner, -glm::dot(L, l.axis) / std::sqrt(d2));
            light += l.radiance * (atten * kParticleScatter);
        }
        return e.color * light;
    };

    // Camera-facing corners: the camera's right and up in world space.
    const glm::vec3 right(fv.view[0][0], fv.view[1][0], fv.view[2][0]), up(fv.view[0][1], fv.view[1][1], fv.view[2][1]);
    constexpr float kCorners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    auto quad = [&](const Particle& p, std::vector<float>& out) {
        for (const auto& c : kCorners) {
            const glm::vec3 x = p.position + (right * c[0] + up * c[1]) * p.radius;
            const glm::vec3 L = radianceAt(x) * (1.0f / kAccumScale);
            // Premultiplied: rgb · coverage, a = coverage. Additive: rgb · brightness.
            const float s = p.alpha;
            out.insert(out.end(), {x.x, x.y, x.z, L.x * s, L.y * s, L.z * s, emissive ? 0.0f : s, c[0], c[1]});
        }
    };

    cmdbuf::CommandWriter& c = w.writer();
    gcm::SurfaceDesc target = gbufferSurface(opt, ctx.res.layout);
    target.target = gcm::SurfaceTarget::TARGET_0;
    std::vector<float> mvp;
    pushRows(mvp, fv.viewProj);
    // Premultiplied (smoke, dust): rgb over what is behind, and a (RT0's luminance / 4) of what is
    // behind scaled by the coverage — the blender has one alpha per fragment and here it is the
    // coverage, so the particle's own (dim, lit) luminance is not added to a; the resolve reads
    // rgb only. Additive (sparks): both added.
    const gcm::BlendDesc blend =
        emissive ? gcm::BlendDesc{.enable = true, .srcRgb = gcm::BlendFactor::ONE, .srcAlpha = gcm::BlendFactor::ONE,
                                  .dstRgb = gcm::BlendFactor::ONE, .dstAlpha = gcm::BlendFactor::ONE}
                 : gcm::BlendDesc{.enable = true, .srcRgb = gcm::BlendFactor::ONE, .srcAlpha = gcm::BlendFactor::ZERO,
                                  .dstRgb = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA, .dstAlpha = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA};
    bool ok = gcm::setRenderTarget(c, target) && c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
              c.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LEQUAL}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
              c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
              c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
              c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) && gcm::setBlend(c, blend) &&
              c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{kVpParticle}) &&
              gcm::setTransformConstants(c, 0, std::span<const float>(mvp)) &&
              c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kParticleVertexStride}, 0) &&
              c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 4, .stride = kParticleVertexStride}, 1) &&
              c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 2, .stride = kParticleVertexStride}, 2);
    for (uint32_t i = 3; i <= kAttrBaked; ++i)
        ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, i);
    if (Status s = w.result(ok); !s) return s;

    // The draws: a program descriptor (no constants) and the batch's vertices, then the commands
    // that read them. A batch is as many quads as one chunk holds beside its commands.
    const uint32_t program = emissive ? kFpParticleAdditive : kFpParticle;
    constexpr uint32_t kDescWords = 4;  // id, 0 constants, padding to 16 bytes
    auto draw = [&](cmdbuf::CommandWriter& cw, uint32_t io, uint32_t quads) {
        const uint32_t v = io + 4 * kDescWords;
        return cw.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = v, .location = gcm::Location::MAIN}, 0) &&
               cw.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = v + 12, .location = gcm::Location::MAIN}, 1) &&
               cw.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = v + 28, .location = gcm::Location::MAIN}, 2) &&
               cw.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
               gcm::drawArrays(cw, gcm::Primitive::QUADS, 0, 4 * quads);
    };
    const uint32_t quadWords = 4 * kParticleVertexFloats;
    const uint32_t chunkWords = w.lastChunk().words;
    // What a chunk leaves for one batch: the tail, the prologue, the data's JUMP, and the draw's
    // commands (under 32 words for any batch a chunk can hold).
    const int64_t room = int64_t{chunkWords} - 1 - 2 * alloc::CommandAllocator::kSyncWords - 1 - kDescWords - 32;
    if (room < quadWords)
        return Error{"a block is too small", "command memory", "a particle batch does not fit in a block", ExitCode::kUsage};
    const uint32_t perBatch = static_cast<uint32_t>(room / quadWords);
    std::vector<uint32_t> scratch(64);
    std::vector<float> verts;
    std::vector<uint32_t> data;
    for (size_t first = 0; first < order.size(); first += perBatch) {
        const uint32_t n = static_cast<uint32_t>(std::min<size_t>(perBatch, order.size() - first));
        verts.clear();
        for (uint32_t k = 0; k < n; ++k) quad(all[order[first + k].second], verts);
        data.assign({program, 0, 0, 0});
        for (float f : verts) data.push_back(f2u(f));
        cmdbuf::CommandWriter dry(scratch);
        CHECK(draw(dry, 0, n));
        if (Status s = w.embed(data, static_cast<uint32_t>(dry.size()), [&](cmdbuf::CommandWriter& cw, uint32_t io) { return draw(cw, io, n); });
            !s)
            return s;
        counts.vertexBytes.fetch_add(uint64_t{4} * verts.size(), std::memory_order_relaxed);
    }
    return {};
}

}  // namespace cf::render
