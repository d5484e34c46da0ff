// The forward pass's coronas (docs/RENDERER.md "Forward pass: particles and coronas"): per light
// with a corona in view, an occlusion query over a small window-aligned quad at the light, then
// its flare added into RT0 under conditional rendering on that query — a light hidden this frame
// draws nothing. The flare's intensity is the corona's fade, which the PPU moves towards the
// visible fraction the previous frame's query measured (the frame never reads a report back
// while it runs).
#include <algorithm>
#include <cmath>

#include "passes/commands.h"
#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;

namespace {

constexpr float kCoronaGain = 0.5f;       // the flare's peak radiance per unit of the light's radiance
constexpr float kCoronaLift = 0.15f;      // m: the query quad sits this much in front of the light (its fixture)
constexpr float kCoronaSourceRadius = 0.1f;  // m: the query quad's half size, 2 … 16 pixels across
constexpr float kMinFade = 1.0f / 1024.0f;   // below it the flare adds nothing visible and is not drawn

}  // namespace

Status writeCoronas(alloc::SubListWriter& w, const PassContext& ctx, const FrameView& fv, CoronaWork& work) {
    const Scene& scene = ctx.scene;
    const RenderOptions& opt = ctx.opt;
    const Layout& L = ctx.res.layout;
    const float W = static_cast<float>(opt.width), H = static_cast<float>(opt.height);

    cmdbuf::CommandWriter& c = w.writer();
    gcm::SurfaceDesc target = gbufferSurface(opt, L);
    target.target = gcm::SurfaceTarget::TARGET_0;
    // Every corner is placed in clip space on the SPU (w = 1): the identity transform.
    std::vector<float> identity;
    pushRows(identity, glm::mat4(1.0f));
    bool ok = gcm::setRenderTarget(c, target) &&
              forwardQuadState(c, {.enable = true, .srcRgb = gcm::BlendFactor::ONE, .srcAlpha = gcm::BlendFactor::ONE,
                                   .dstRgb = gcm::BlendFactor::ONE, .dstAlpha = gcm::BlendFactor::ONE},
                               identity);
    if (Status s = w.result(ok); !s) return s;

    constexpr uint32_t kDescWords = 4;  // the flare's descriptor: id, 0 constants, padding
    constexpr uint32_t kQuadWords = 4 * kParticleVertexFloats;
    std::vector<uint32_t> scratch(128);
    for (uint32_t j = 0; j < work.lights.size(); ++j) {
        work.samples[j] = 0;
        const Light& l = scene.lights[work.lights[j]];
        const glm::vec3 toEye = fv.eye - l.position;
        const float dist = glm::length(toEye);
        if (dist <= kCoronaLift * 2.0f) continue;
        const glm::vec3 q = l.position + toEye * (kCoronaLift / dist);
        const glm::vec4 v = fv.view * glm::vec4(q, 1.0f);
        if (-v.z < std::max(fv.znear * 2.0f, 0.3f)) continue;  // behind or at the camera
        const glm::vec4 clip = fv.proj * v;
        const glm::vec3 ndc = glm::vec3(clip) / clip.w;
        if (std::abs(ndc.x) > 1.0f || std::abs(ndc.y) > 1.0f || ndc.z > 1.0f) continue;  // out of view: no query
        // The query quad: whole pixels around the light's, clipped to the viewport. Its samples
        // when nothing hides it: its pixels times the samples per pixel.
        const float wx = (ndc.x * 0.5f + 0.5f) * W, wy = (0.5f - ndc.y * 0.5f) * H;
        const float px = kCoronaSourceRadius * fv.proj[1][1] * 0.5f * H / -v.z;
        const float side = std::clamp(std::round(2.0f * px), 2.0f, 16.0f);
        const float x0 = std::max(0.0f, std::floor(wx - side * 0.5f)), x1 = std::min(W, x0 + side);
        const float y0 = std::max(0.0f, std::floor(wy - side * 0.5f)), y1 = std::min(H, y0 + side);
        if (x1 <= x0 || y1 <= y0) continue;
        const uint32_t samples = static_cast<uint32_t>((x1 - x0) * (y1 - y0)) * L.sx * L.sy;
        auto nx = [&](float x) { return 2.0f * x / W - 1.0f; };
        auto ny = [&](float y) { return 1.0f - 2.0f * y / H; };
        // The flare: a screen-aligned quad of the corona's size at the light's distance.
        const float fade = work.fade[j];
        const bool flare = fade >= kMinFade;
        const float rx = l.coronaSize * fv.proj[0][0] / -v.z, ry = l.coronaSize * fv.proj[1][1] / -v.z;
        const glm::vec3 rgb = l.color * (l.intensity * kCoronaGain * fade / kAccumScale);
        std::vector<uint32_t> data = {kFpCorona, 0, 0, 0};
        auto vertex = [&](float x, float y, const glm::vec3& col, float u, float uv) {
            for (float f : {x, y, ndc.z, col.x, col.y, col.z, 0.0f, u, uv, -v.z}) data.push_back(f2u(f));
        };
        const glm::vec3 none(0.0f);
        vertex(nx(x0), ny(y0), none, -1, -1), vertex(nx(x1), ny(y0), none, 1, -1);
        vertex(nx(x1), ny(y1), none, 1, 1), vertex(nx(x0), ny(y1), none, -1, 1);
        if (flare) {
            vertex(ndc.x - rx, ndc.y - ry, rgb, -1, -1), vertex(ndc.x + rx, ndc.y - ry, rgb, 1, -1);
            vertex(ndc.x + rx, ndc.y + ry, rgb, 1, 1), vertex(ndc.x - rx, ndc.y + ry, rgb, -1, 1);
        }
        const uint32_t report = (kFirstCoronaReport + j) * gpu::kReportStride;
        auto commands = [&](cmdbuf::CommandWriter& cw, uint32_t io) {
            auto arrays = [&](uint32_t at) {
                return cw.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = at, .location = gcm::Location::MAIN}, 0) &&
                       cw.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = at + 12, .location = gcm::Location::MAIN}, 1) &&
                       cw.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = at + 28, .location = gcm::Location::MAIN}, 2);
            };
            const uint32_t verts = io + 4 * kDescWords;
            // The query: depth test on, no colour, the null program.
            bool r = cw.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
                     cw.put(a::NV4097_SET_COLOR_MASK{.b = false, .g = false, .r = false, .a = false}) &&
                     cw.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) /* the null program */ && arrays(verts) &&
                     cw.put(a::NV4097_CLEAR_REPORT_VALUE{.type = gcm::ReportType::ZPASS_PIXEL_CNT}) &&
                     cw.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = true}) &&
                     gcm::drawArrays(cw, gcm::Primitive::QUADS, 0, 4) &&
                     cw.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = false}) &&
                     cw.put(a::NV4097_GET_REPORT{.offset = report, .type = gcm::ReportType::ZPASS_PIXEL_CNT});
            if (!flare) return r;
            // The flare, only where the query counted a sample; over everything (no depth test:
            // the query decided its visibility, the fade its intensity).
            return r && cw.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = report}) &&
                   cw.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false}) &&
                   cw.put(a::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
                   cw.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
                   arrays(verts + 4 * kQuadWords) && gcm::drawArrays(cw, gcm::Primitive::QUADS, 0, 4) &&
                   cw.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0});
        };
        cmdbuf::CommandWriter dry(scratch);
        CHECK(commands(dry, 0));
        if (Status s = w.embed(data, static_cast<uint32_t>(dry.size()), commands); !s) return s;
        work.samples[j] = samples;
    }
    return {};
}

}  // namespace cf::render
