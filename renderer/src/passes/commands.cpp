#include "passes/commands.h"

#include "gpu_emu/rsx.h"

namespace cf::render {

namespace a = cmdbuf::args;
using cmdbuf::Method;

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

gcm::SurfaceDesc gbufferSurface(const RenderOptions& opt, const Layout& L) {
    return {.antialias = gcm::antialiasFor(opt.msaa), .target = gcm::SurfaceTarget::TARGET_MRT3,
            .colorOffset = {L.rt[0], L.rt[1], L.rt[2], L.rt[3]}, .colorPitch = {L.colorPitch, L.colorPitch, L.colorPitch, L.colorPitch},
            .zetaOffset = L.zeta, .zetaPitch = L.zetaPitch, .width = opt.width, .height = opt.height};
}

bool surfaceGBuffer(cmdbuf::CommandWriter& w, const RenderOptions& opt, const Layout& layout) {
    return gcm::setRenderTarget(w, gbufferSurface(opt, layout));
}

Status passEnd(alloc::SubListWriter& w, uint32_t p) {
    return w.result(gcm::writeBackEndLabel(w.writer(), kPassLabel * gpu::kLabelStride, gpu::backEndSemaphoreValue(p)));
}

gcm::TextureDesc textureDesc(const GpuTexture& t, bool linearFilter, uint32_t wrap, uint32_t format) {
        const uint32_t texelBytes = format == gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT ? 8 : 4;
    return {.offset = t.offset, .format = format, .width = t.width, .height = t.height, .pitch = t.width * texelBytes,
            .levels = t.levels, .wrap = wrap,
            .minFilter = linearFilter ? gcm::TextureMinFilter::LINEAR_NEAREST : gcm::TextureMinFilter::NEAREST,
            .magFilter = linearFilter ? gcm::TextureMagFilter::LINEAR : gcm::TextureMagFilter::NEAREST};
}

bool bindGBuffer(cmdbuf::CommandWriter& w, const RenderOptions& opt, const Layout& layout) {
    const Layout& L = layout;
    const uint32_t tw = opt.width * L.sx, th = opt.height * L.sy;
    bool ok = bindTexture(w, 0, GpuTexture{L.zeta, tw, th, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE, gcm::TextureFormat::DEPTH24_D8);
    for (uint32_t i = 1; i < 4; ++i) ok = ok && bindTexture(w, i, GpuTexture{L.rt[i], tw, th, 1}, false, gcm::TextureWrap::CLAMP_TO_EDGE);
    return ok;
}

bool shadowMapTarget(cmdbuf::CommandWriter& c, uint32_t zetaOffset, uint32_t size, uint32_t vertexProgram, float zMin, float zMax) {
    const gcm::SurfaceDesc target{.target = gcm::SurfaceTarget::NONE, .zetaOffset = zetaOffset, .zetaPitch = size * 4, .width = size, .height = size};
    bool ok = gcm::setSurface(c, target) && gcm::setScissor(c, 0, 0, size, size) &&
              gcm::setViewport(c, 0.0f, 0.0f, static_cast<float>(size), static_cast<float>(size), zMin, zMax) &&
              c.put(a::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) && c.put(a::NV4097_SET_STENCIL_TEST_ENABLE{.enable = false}) &&
              c.put(a::NV4097_SET_BLEND_ENABLE{.enable = false}) && c.put(a::NV4097_SET_COLOR_MASK{}) &&
              c.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) && c.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}) &&
              c.put(a::NV4097_SET_DEPTH_MASK{.enable = true}) && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
              c.put(a::NV4097_SET_ZSTENCIL_CLEAR_VALUE{.stencil = 0, .depth = 0xFFFFFF}) && c.put(a::NV4097_SET_STENCIL_MASK{.mask = 0xFF}) &&
              c.putRaw(Method::NV4097_CLEAR_SURFACE, 0, 0x3) &&
              c.put(a::NV4097_SET_SHADER_PROGRAM{.location = 0, .offset = 0}) /* the null program: depth only */ &&
              c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{vertexProgram});
    for (uint32_t i = 1; i <= kAttrBaked; ++i)
        ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, i);
    return ok;
}

bool drawCaster(cmdbuf::CommandWriter& c, const GpuMesh& gm, std::span<const float> constants) {
    return gcm::setTransformConstants(c, 0, constants) &&
           c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kMeshVertexStride}, 0) &&
           c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = gm.vertices}, 0) &&
           c.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = gm.indices}) &&
           c.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U32}) &&
           gcm::drawIndexed(c, gcm::Primitive::TRIANGLES, 0, gm.indexCount);
}

bool fullScreenTriangle(cmdbuf::CommandWriter& c, uint32_t vertexBuffer) {
    bool ok = c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{kVpFullScreen}) &&
              c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = 12}, 0);
    for (uint32_t i = 1; i <= kAttrBaked; ++i)
        ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, i);
    return ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vertexBuffer}, 0) &&
           gcm::drawArrays(c, gcm::Primitive::TRIANGLES, 0, 3);
}

}  // namespace cf::render
