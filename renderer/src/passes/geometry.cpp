// The geometry pass (the G-buffer): the PPU orders and splits the objects; each SPU job culls its
// share against the frustum and draws the visible objects with their state, constants and program.
#include <algorithm>
#include <cmath>

#include "passes/commands.h"
#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;
using cmdbuf::Method;

GeometrySplit splitGeometry(const PassContext& ctx, const FrameView& fv, double t) {
    const Scene& scene = ctx.scene;
    const RenderOptions& opt = ctx.opt;
    // The PPU's part: order the objects front to back (early depth rejection in the geometry
    // pass), then split them over the geometry jobs by triangle count. Culling is the jobs' work.
    const glm::vec3 eye = fv.eye;
    std::vector<uint32_t> order;
    std::vector<float> distance(scene.objects.size());
    for (uint32_t i = 0; i < scene.objects.size(); ++i) {
        const Object& o = scene.objects[i];
        if (o.mesh < 0 || static_cast<size_t>(o.mesh) >= scene.meshes.size()) continue;
        if (scene.transparent(i)) continue;  // the forward pass's (passes/transparent.cpp)
        const Bounds b = scene.meshes[static_cast<size_t>(o.mesh)].bounds.transformed(scene.objectWorld(i, t));
        distance[i] = glm::length(glm::clamp(eye, b.min, b.max) - eye);
        order.push_back(i);
    }
    std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return distance[x] < distance[y]; });
    const size_t total = scene.triangleCount();
    GeometrySplit split;
    split.objects = order.size();
    const size_t per = std::max<size_t>(1, (total + opt.geometryJobs - 1) / opt.geometryJobs);
    size_t begin = 0, acc = 0;
    for (size_t i = 0; i < order.size(); ++i) {
        acc += scene.meshes[static_cast<size_t>(scene.objects[order[i]].mesh)].triangleCount();
        if (acc >= per * (split.parts.size() + 1) || i + 1 == order.size()) {
            split.parts.emplace_back(order.begin() + static_cast<ptrdiff_t>(begin), order.begin() + static_cast<ptrdiff_t>(i + 1));
            begin = i + 1;
        }
    }
    return split;
}

Status writeGeometry(alloc::SubListWriter& w, const PassContext& ctx, std::span<const uint32_t> objects, const FrameView& fv,
                     double t, double tPrev, std::atomic<uint64_t>& visibleCount, std::atomic<uint64_t>& triangleCount) {
    const Scene& scene = ctx.scene;
    const RenderOptions& opt = ctx.opt;
    const FrameResources& res = ctx.res;
    // Every job sets the state it relies on: jobs run in any order, and the RSX state a job's
    // list starts with is whatever the previous slot's list left.
    cmdbuf::CommandWriter& cw = w.writer();
    const bool target = surfaceGBuffer(cw, opt, res.layout) && cw.put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}) &&
                        cw.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}) && cw.put(a::NV4097_SET_DEPTH_MASK{.enable = true}) &&
                        cw.put(a::NV4097_SET_BLEND_ENABLE{.enable = false});
    if (!target) return w.result(false);
    int lastAlbedo = -2, lastNormal = -2, lastCull = -1;
    std::vector<float> consts;
    consts.reserve(kDynamicConstants * 4);
    uint64_t visible = 0, triangles = 0;
    for (uint32_t oi : objects) {
        const Object& o = scene.objects[oi];
        const Mesh& mesh = scene.meshes[static_cast<size_t>(o.mesh)];
        const GpuMesh& gm = res.meshes[static_cast<size_t>(o.mesh)];
        if (gm.indexCount == 0) continue;
        const glm::mat4 world = scene.objectWorld(oi, t);
        if (!fv.frustum.visible(mesh.bounds.transformed(world))) continue;  // visibility culling on the SPU
        ++visible;
        triangles += gm.indexCount / 3;
        const glm::mat4 prevWorld = scene.objectWorld(oi, tPrev);
        const Material& mat = scene.materials[static_cast<size_t>(mesh.material)];

        consts.clear();
        pushRows(consts, fv.viewProj * world);
        pushRows(consts, fv.prevViewProj * prevWorld);
        pushRows3(consts, glm::transpose(glm::inverse(glm::mat3(fv.view * world))));
        const bool dynamic = o.dynamic;
        if (dynamic) {
            // "A unique SH … for that object and frame": the probe blend and baked sun
            // visibility where the object is now.
            float sunVisibility = 1.0f;
            const SH9 sh = scene.probeLight(oi, world, &sunVisibility);
            for (const glm::vec3& c : sh) consts.insert(consts.end(), {c.x, c.y, c.z, 0.0f});
            pushRows3(consts, glm::transpose(glm::inverse(glm::mat3(world))));
            consts.insert(consts.end(), {sunVisibility, 0.0f, 0.0f, 0.0f});
        }
        const float fp[kGBufferFpConstants * 4] = {
            mat.albedo.x, mat.albedo.y, mat.albedo.z, mat.alpha,
            mat.emissive.x, mat.emissive.y, mat.emissive.z, mat.alphaCutoff,
            std::clamp(std::log2(std::max(mat.specPower, 1.0f)) / kSpecPowerLog2Range, 0.0f, 1.0f), std::clamp(mat.specIntensity, 0.0f, 1.0f), mat.albedoTexture >= 0 ? 1.0f : 0.0f, mat.normalTexture >= 0 && !mesh.tangents.empty() ? 1.0f : 0.0f,
            scene.ambient.x, scene.ambient.y, scene.ambient.z, mat.normalScale,
            opt.width / 2.0f, opt.height / 2.0f, 0.0f, 0.0f};
        uint32_t desc[2 + kGBufferFpConstants * 4];
        desc[0] = mat.alphaMask ? kFpGBufferMasked : kFpGBuffer;
        desc[1] = kGBufferFpConstants;
        for (size_t i = 0; i < std::size(fp); ++i) desc[2 + i] = f2u(fp[i]);
        // The object's state, then its program and draw (drawIndexedWithProgram places the
        // program's descriptor in the chunk of the commands that read it). What the state writes
        // is decided here, so its word count is exact.
        const bool baked = !dynamic && res.baked[oi];
        const bool bindAlbedo = mat.albedoTexture != lastAlbedo && mat.albedoTexture >= 0;
        const bool bindNormal = mat.normalTexture != lastNormal && mat.normalTexture >= 0;
        const int cull = mat.doubleSided ? 0 : 1;
        const bool setCull = cull != lastCull;
        lastAlbedo = mat.albedoTexture, lastNormal = mat.normalTexture, lastCull = cull;
        const size_t stateWords = gcm::kPutWords * (1 + 8 + (baked ? 2 : 1) + (setCull ? 1 : 0) + 2) +
                                  gcm::transformConstantWords(consts.size()) +
                                  gcm::kBindTexture2DWords * ((bindAlbedo ? 1 : 0) + (bindNormal ? 1 : 0));
        auto writeState = [&](cmdbuf::CommandWriter& c) {
            bool ok = c.put(a::NV4097_SET_TRANSFORM_PROGRAM_START{dynamic ? kVpGeometryDynamic : kVpGeometryStatic}) &&
                      gcm::setTransformConstants(c, 0, std::span<const float>(consts));
            const uint32_t vb = gm.vertices;
            ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kMeshVertexStride}, kAttrPosition) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb}, kAttrPosition) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = kMeshVertexStride}, kAttrNormal) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb + 12}, kAttrNormal) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 2, .stride = kMeshVertexStride}, kAttrUv) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb + 24}, kAttrUv) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 4, .stride = kMeshVertexStride}, kAttrTangent) &&
                 c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = vb + 32}, kAttrTangent);
            if (baked)
                ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 4, .stride = 16}, kAttrBaked) &&
                     c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = res.baked[oi]}, kAttrBaked);
            else
                ok = ok && c.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 0, .stride = 0}, kAttrBaked);
            if (bindAlbedo) ok = ok && bindTexture(c, 0, res.textures[static_cast<size_t>(mat.albedoTexture)], true, gcm::TextureWrap::WRAP);
            if (bindNormal) ok = ok && bindTexture(c, 1, res.textures[static_cast<size_t>(mat.normalTexture)], true, gcm::TextureWrap::WRAP);
            if (setCull) ok = ok && c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = cull == 1});
            ok = ok && c.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = gm.indices}) &&
                 c.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U32});
            return ok;
        };
        if (Status s = drawIndexedWithProgram(w, desc, gm.indexCount, static_cast<uint32_t>(stateWords), writeState); !s) return s;
    }
    visibleCount.fetch_add(visible, std::memory_order_relaxed);
    triangleCount.fetch_add(triangles, std::memory_order_relaxed);
    return {};
}

}  // namespace cf::render
