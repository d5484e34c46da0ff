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

bool forwardQuadState(cmdbuf::CommandWriter& c, const gcm::BlendDesc& blend, std::span<const float> clipRows) {
    bool ok = c.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LEQUAL}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
              c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
              c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
              c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) && gcm::setBlend(c, blend) &&
              c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{kVpParticle}) && gcm::setTransformConstants(c, 0, clipRows) &&
              c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kParticleVertexStride}, 0) &&
              c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 4, .stride = kParticleVertexStride}, 1) &&
              c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kParticleVertexStride}, 2);
    for (uint32_t i = 3; i <= kAttrBaked; ++i)
        ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, i);
    return ok;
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
            const float depth = -(fv.view * glm::vec4(x, 1.0f)).z;
            out.insert(out.end(), {x.x, x.y, x.z, L.x * s, L.y * s, L.z * s, emissive ? 0.0f : s, c[0], c[1], depth});
        }
    };

    cmdbuf::CommandWriter& c = w.writer();
    const Layout& Lo = ctx.res.layout;
    const bool half = opt.particlesHalfRes;
    const uint32_t Wh = halfSize(opt.width), Hh = halfSize(opt.height);
    gcm::SurfaceDesc target = gbufferSurface(opt, Lo);
    target.target = gcm::SurfaceTarget::TARGET_0;
    if (half)
        target = {.colorFormat = gcm::SurfaceColorFormat::F_W16Z16Y16X16, .target = gcm::SurfaceTarget::TARGET_0,
                  .colorOffset = {Lo.particlesHalf}, .colorPitch = {Wh * 8}, .zetaOffset = Lo.zeta, .zetaPitch = Wh * 4,
                  .width = Wh, .height = Hh};
    std::vector<float> mvp;
    pushRows(mvp, fv.viewProj);
    // Premultiplied (smoke, dust): rgb over what is behind, and a (RT0's luminance / 4) of what is
    // behind scaled by the coverage — the blender has one alpha per fragment and here it is the
    // coverage, so the particle's own (dim, lit) luminance is not added to a; the resolve reads
    // rgb only. Additive (sparks): both added. Half resolution: a accumulates the coverage
    // (1 − Π(1 − α)) for the composite; additive particles add rgb only.
    const uint32_t ONE = gcm::BlendFactor::ONE, ZERO = gcm::BlendFactor::ZERO, INV = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA;
    const gcm::BlendDesc blend = emissive ? gcm::BlendDesc{.enable = true, .srcRgb = ONE, .srcAlpha = half ? ZERO : ONE, .dstRgb = ONE, .dstAlpha = ONE}
                                          : gcm::BlendDesc{.enable = true, .srcRgb = ONE, .srcAlpha = half ? ONE : ZERO, .dstRgb = INV, .dstAlpha = INV};
    // Half resolution: no depth buffer of that size; the program tests against the half-size
    // depth on unit 0.
    const gcm::TextureDesc halfDepth =
        textureDesc(GpuTexture{Lo.particlesDepth, Wh, Hh, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE, gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT);
    bool ok = gcm::setRenderTarget(c, target) && c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = !half}) &&
              (!half || gcm::bindTexture2D(c, 0, halfDepth)) &&
              forwardQuadState(c, blend, mvp);
    if (Status s = w.result(ok); !s) return s;

    // The draws: a program descriptor (no constants) and the batch's vertices, then the commands
    // that read them. A batch is as many quads as one chunk holds beside its commands.
    const uint32_t program = half ? (emissive ? kFpParticleHalfAdditive : kFpParticleHalf) : (emissive ? kFpParticleAdditive : kFpParticle);
    constexpr uint32_t kDescWords = 8;  // id, its constant count (0 or 1), the constant, padding to 16 bytes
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
    // What a chunk leaves for one batch's data and commands: all but the tail, the prologue, the
    // data's JUMP and the descriptor. A batch is the most quads that fit with their draw's commands.
    const int64_t room = int64_t{chunkWords} - 1 - 2 * alloc::CommandAllocator::kSyncWords - 1 - kDescWords;
    auto drawCommandWords = [](uint32_t quads) { return static_cast<int64_t>(4 * gcm::kPutWords + gcm::drawWords(4 * quads)); };
    uint32_t perBatch = room > 0 ? static_cast<uint32_t>(room / quadWords) : 0;
    while (perBatch > 0 && int64_t{perBatch} * quadWords + drawCommandWords(perBatch) > room) --perBatch;
    if (perBatch == 0)
        return Error{"a block is too small", "command memory", "a particle batch does not fit in a block", ExitCode::kUsage};
    std::vector<uint32_t> scratch(static_cast<size_t>(drawCommandWords(perBatch)));
    std::vector<float> verts;
    std::vector<uint32_t> data;
    for (size_t first = 0; first < order.size(); first += perBatch) {
        const uint32_t n = static_cast<uint32_t>(std::min<size_t>(perBatch, order.size() - first));
        verts.clear();
        for (uint32_t k = 0; k < n; ++k) quad(all[order[first + k].second], verts);
        data.assign({program, half ? 1u : 0u, f2u(1.0f / static_cast<float>(Wh)), f2u(1.0f / static_cast<float>(Hh)), 0, 0, 0, 0});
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

namespace {

// The half-size passes' constants 0–1 (programs.h kFpParticleDepth).
std::vector<uint32_t> depthConstants(const RenderOptions& opt, const Layout& L, const FrameView& fv) {
    const bool ortho = fv.proj[3][3] > 0.5f;
    return {f2u(static_cast<float>(L.sx)), f2u(static_cast<float>(L.sy)), f2u(static_cast<float>(opt.width)),
            f2u(static_cast<float>(opt.height)), f2u(fv.proj[2][2]), f2u(fv.proj[3][2]), f2u(ortho ? 1.0f : 0.0f), 0};
}

constexpr uint32_t kHalfStateWords = 7 * gcm::kPutWords;
bool halfState(cmdbuf::CommandWriter& c) {
    return c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
           c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) && c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
           c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) &&
           c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
           c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false});
}

gcm::SurfaceDesc halfTarget(const RenderOptions& opt, const Layout& L, uint32_t offset) {
    const uint32_t Wh = halfSize(opt.width), Hh = halfSize(opt.height);
    return {.colorFormat = gcm::SurfaceColorFormat::F_W16Z16Y16X16, .target = gcm::SurfaceTarget::TARGET_0, .colorOffset = {offset},
            .colorPitch = {Wh * 8}, .zetaOffset = L.zeta, .zetaPitch = Wh * 4, .width = Wh, .height = Hh};
}

}  // namespace

Status writeParticleDepth(alloc::SubListWriter& w, const PassContext& ctx, const FrameView& fv) {
    const RenderOptions& opt = ctx.opt;
    const Layout& L = ctx.res.layout;
    std::vector<uint32_t> desc = {kFpParticleDepth, 2};
    for (uint32_t k : depthConstants(opt, L, fv)) desc.push_back(k);
    const uint32_t consumer =
        static_cast<uint32_t>(gcm::kSetRenderTargetWords + kHalfStateWords + gcm::kPutWords + gcm::kBindTexture2DWords + kFullScreenTriangleWords);
    return w.embed(desc, consumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        return gcm::setRenderTarget(c, halfTarget(opt, L, L.particlesDepth)) && halfState(c) &&
               c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
               bindTexture(c, 0, GpuTexture{L.zeta, opt.width * L.sx, opt.height * L.sy, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE,
                           gcm::TextureFormat::DEPTH24_D8) &&
               fullScreenTriangle(c, ctx.res.fullScreenVb);
    });
}

Status writeParticleClear(alloc::SubListWriter& w, const PassContext& ctx) {
    cmdbuf::CommandWriter& c = w.writer();
    return w.result(gcm::setRenderTarget(c, halfTarget(ctx.opt, ctx.res.layout, ctx.res.layout.particlesHalf)) &&
                    c.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
                    c.put(a::NV4097_SET_COLOR_CLEAR_VALUE::unpack(0)) && c.putRaw(cmdbuf::Method::NV4097_CLEAR_SURFACE, 0, 0xF0));
}

Status writeParticleComposite(alloc::SubListWriter& w, const PassContext& ctx, const FrameView& fv) {
    const RenderOptions& opt = ctx.opt;
    const Layout& L = ctx.res.layout;
    const uint32_t Wh = halfSize(opt.width), Hh = halfSize(opt.height);
    std::vector<uint32_t> desc = {kFpParticleComposite, 3};
    for (uint32_t k : depthConstants(opt, L, fv)) desc.push_back(k);
    for (float f : {static_cast<float>(Wh), static_cast<float>(Hh), 0.0f, 0.0f}) desc.push_back(f2u(f));
    gcm::SurfaceDesc target = gbufferSurface(opt, L);
    target.target = gcm::SurfaceTarget::TARGET_0;
    const GpuTexture depthTex{L.particlesDepth, Wh, Hh, 1}, colourTex{L.particlesHalf, Wh, Hh, 1};
    constexpr auto F16 = gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT;
    const uint32_t consumer = static_cast<uint32_t>(gcm::kSetRenderTargetWords + kHalfStateWords + gcm::kSetBlendWords + gcm::kPutWords +
                                                    3 * gcm::kBindTexture2DWords + kFullScreenTriangleWords);
    return w.embed(desc, consumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        // Premultiplied over RT0; a of what is behind scaled by the coverage, as the full-size draws.
        return gcm::setRenderTarget(c, target) && halfState(c) &&
               gcm::setBlend(c, {.enable = true, .srcRgb = gcm::BlendFactor::ONE, .srcAlpha = gcm::BlendFactor::ZERO,
                                 .dstRgb = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA, .dstAlpha = gcm::BlendFactor::ONE_MINUS_SRC_ALPHA}) &&
               c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
               bindTexture(c, 0, GpuTexture{L.zeta, opt.width * L.sx, opt.height * L.sy, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE,
                           gcm::TextureFormat::DEPTH24_D8) &&
               bindTexture(c, 1, depthTex, false, gcm::TextureWrap::CLAMP_TO_EDGE, F16) &&
               bindTexture(c, 2, colourTex, false, gcm::TextureWrap::CLAMP_TO_EDGE, F16) && fullScreenTriangle(c, ctx.res.fullScreenVb);
    });
}

}  // namespace cf::render
