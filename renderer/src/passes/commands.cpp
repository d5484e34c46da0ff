#include "passes/commands.h"

#include "gpu_emu/rsx.h"
#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;
namespace gcm = cmdbuf::gcm;
using cmdbuf::Method;

bool putConstants(cmdbuf::CommandWriter& w, uint32_t slot, std::span<const float> floats) {
    bool ok = true;
    for (size_t at = 0; at < floats.size() && ok; at += 32) {
        const size_t n = std::min<size_t>(32, floats.size() - at);
        uint32_t words[32];
        for (size_t i = 0; i < n; ++i) words[i] = f2u(floats[at + i]);
        ok = w.put(a::NV4097_SET_TRANSFORM_CONSTANT_LOAD{static_cast<uint32_t>(slot + at / 4)}) &&
             w.putArray(Method::NV4097_SET_TRANSFORM_CONSTANT, 0, std::span<const uint32_t>(words, n));
    }
    return ok;
}

void pushRows(std::vector<float>& out, const glm::mat4& m, int rows) {
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < 4; ++c) out.push_back(m[c][r]);  // glm is column-major
}
void pushRows3(std::vector<float>& out, const glm::mat3& m) {
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) out.push_back(m[c][r]);
        out.push_back(0.0f);
    }
}

Status surfaceGBuffer(cmdbuf::CommandWriter& w, const RenderOptions& opt, const Layout& layout) {
    const Layout& L = layout;
    const uint32_t aa = opt.msaa == 4 ? gcm::SurfaceAntialias::SQUARE_CENTERED_4
                      : opt.msaa == 2 ? gcm::SurfaceAntialias::DIAGONAL_CENTERED_2 : gcm::SurfaceAntialias::CENTER_1;
    const float scale[4] = {opt.width / 2.0f, -(opt.height / 2.0f), 0.5f, 0.0f};
    const float offset[4] = {opt.width / 2.0f, opt.height / 2.0f, 0.5f, 0.0f};
    uint32_t sw[4], ow[4];
    for (int i = 0; i < 4; ++i) sw[i] = f2u(scale[i]), ow[i] = f2u(offset[i]);
    const bool ok =
        w.put(a::NV4097_SET_SURFACE_FORMAT{.color = gcm::SurfaceColorFormat::A8R8G8B8, .depth = gcm::SurfaceDepthFormat::Z24S8,
                                           .type = gcm::SurfaceType::PITCH, .antialias = aa}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_TARGET{.target = gcm::SurfaceTarget::TARGET_MRT3}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_AOFFSET{.offset = L.rt[0]}) && w.put(a::NV4097_SET_SURFACE_PITCH_A{.pitch = L.colorPitch}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_BOFFSET{.offset = L.rt[1]}) && w.put(a::NV4097_SET_SURFACE_PITCH_B{.pitch = L.colorPitch}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_COFFSET{.offset = L.rt[2]}) && w.put(a::NV4097_SET_SURFACE_PITCH_C{.pitch = L.colorPitch}) &&
        w.put(a::NV4097_SET_SURFACE_COLOR_DOFFSET{.offset = L.rt[3]}) && w.put(a::NV4097_SET_SURFACE_PITCH_D{.pitch = L.colorPitch}) &&
        w.put(a::NV4097_SET_SURFACE_ZETA_OFFSET{.offset = L.zeta}) && w.put(a::NV4097_SET_SURFACE_PITCH_Z{.pitch = L.zetaPitch}) &&
        w.put(a::NV4097_SET_SURFACE_CLIP_HORIZONTAL{.x = 0, .width = opt.width}) &&
        w.put(a::NV4097_SET_SURFACE_CLIP_VERTICAL{.y = 0, .height = opt.height}) &&
        w.put(a::NV4097_SET_SCISSOR_HORIZONTAL{.x = 0, .width = opt.width}) &&
        w.put(a::NV4097_SET_SCISSOR_VERTICAL{.y = 0, .height = opt.height}) &&
        w.putArray(Method::NV4097_SET_VIEWPORT_SCALE, 0, sw) && w.putArray(Method::NV4097_SET_VIEWPORT_OFFSET, 0, ow);
    CHECK(ok);
    return {};
}

Status passEnd(alloc::SubListWriter& w, uint32_t p) {
    if (Status s = w.ensure(4); !s) return s;
    CHECK(w.writer().put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = kPassLabel * gpu::kLabelStride}) &&
          w.writer().put(a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = gpu::backEndSemaphoreValue(p)}));
    return {};
}

bool bindTexture(cmdbuf::CommandWriter& w, uint32_t unit, const GpuTexture& t, bool linearFilter, uint32_t wrap, uint32_t format) {
    return w.put(a::NV4097_SET_TEXTURE_OFFSET{.offset = t.offset}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_FORMAT{.location = gcm::LocationPlus1::LOCAL, .dimension = 2,
                                              .format = format, .linear = true, .format_bit7 = true,
                                              .mipmap = t.levels}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_ADDRESS{.wrap_s = wrap, .wrap_t = wrap, .wrap_r = wrap}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_CONTROL0{.max_lod = 12 * 256, .enable = true}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_FILTER{.min = linearFilter ? gcm::TextureMinFilter::LINEAR_NEAREST : gcm::TextureMinFilter::NEAREST,
                                              .mag = linearFilter ? gcm::TextureMagFilter::LINEAR : gcm::TextureMagFilter::NEAREST}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_IMAGE_RECT{.height = t.height, .width = t.width}, unit) &&
           w.put(a::NV4097_SET_TEXTURE_CONTROL3{.pitch = t.width * 4, .depth = 1}, unit);
}

Status drawIndexedAndEnd(alloc::SubListWriter& w, uint32_t indexCount) {
    uint32_t first = 0;
    std::vector<uint32_t> words;
    for (uint32_t left = (indexCount + 255) / 256; left > 0;) {
        const uint32_t room = static_cast<uint32_t>(std::max<size_t>(w.writer().remaining(), 3) - 3);
        const uint32_t n = std::min<uint32_t>({left, room, 2047});
        if (n == 0) {
            if (Status s = w.ensure(64); !s) return s;
            continue;
        }
        words.clear();
        for (uint32_t i = 0; i < n; ++i) {
            const uint32_t count = std::min<uint32_t>(256, indexCount - first);
            words.push_back(a::NV4097_DRAW_INDEX_ARRAY{.first = first, .count = count}.pack());
            first += count;
        }
        CHECK(w.writer().putNonIncreasing(Method::NV4097_DRAW_INDEX_ARRAY, 0, words));
        left -= n;
    }
    if (Status s = w.ensure(2); !s) return s;
    CHECK(w.writer().put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END}));
    return {};
}

bool bindGBuffer(cmdbuf::CommandWriter& w, const RenderOptions& opt, const Layout& layout) {
    const Layout& L = layout;
    const uint32_t tw = opt.width * L.sx, th = opt.height * L.sy;
    bool ok = bindTexture(w, 0, GpuTexture{L.zeta, tw, th, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE, gcm::TextureFormat::DEPTH24_D8);
    for (uint32_t i = 1; i < 4; ++i) ok = ok && bindTexture(w, i, GpuTexture{L.rt[i], tw, th, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE);
    return ok;
}

Status fullScreenTriangle(alloc::SubListWriter& w, uint32_t vertexBuffer) {
    if (Status s = w.ensure(kFullScreenTriangleWords); !s) return s;
    cmdbuf::CommandWriter& c = w.writer();
    CHECK(c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{kVpFullScreen}) &&
          c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = 12}, 0));
    for (uint32_t i = 1; i <= kAttrBaked; ++i)
        CHECK(c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, i));
    CHECK(c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vertexBuffer}, 0) &&
          c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES}) &&
          c.put(a::NV4097_DRAW_ARRAYS{.first = 0, .count = 3}) &&
          c.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END}));
    return {};
}

}  // namespace cf::render
