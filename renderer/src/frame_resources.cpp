#include "frame_resources.h"

#include <algorithm>
#include <cmath>
#include <span>

#include "common/check.h"
#include "programs.h"

namespace cf::render {

namespace {

uint32_t align(uint32_t v, uint32_t a) { return (v + a - 1) / a * a; }

// The light volumes: an icosphere and a cone that contain the unit sphere / the unit cone, so the
// volume covers every pixel the light can reach.
struct VolumeMesh {
    std::vector<float> positions;  // xyz
    std::vector<uint32_t> indices;
};

VolumeMesh icosphere() {
    const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
    std::vector<glm::vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    std::vector<uint32_t> f = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2, 10, 7, 6, 7, 1, 8,
                               3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};
    for (glm::vec3& p : v) p = glm::normalize(p);
    // One subdivision: 80 faces.
    std::vector<uint32_t> g;
    for (size_t i = 0; i < f.size(); i += 3) {
        const uint32_t a = f[i], b = f[i + 1], c = f[i + 2];
        auto mid = [&](uint32_t x, uint32_t y) {
            v.push_back(glm::normalize(v[x] + v[y]));
            return static_cast<uint32_t>(v.size() - 1);
        };
        const uint32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
        g.insert(g.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    // Scale so every face lies outside the unit sphere (the faces' nearest points are their planes).
    float minDist = 1.0f;
    for (size_t i = 0; i < g.size(); i += 3) {
        const glm::vec3 n = glm::normalize(glm::cross(v[g[i + 1]] - v[g[i]], v[g[i + 2]] - v[g[i]]));
        minDist = std::min(minDist, std::abs(glm::dot(n, v[g[i]])));
    }
    VolumeMesh m;
    for (const glm::vec3& p : v) m.positions.insert(m.positions.end(), {p.x / minDist, p.y / minDist, p.z / minDist});
    m.indices = g;
    return m;
}

// Apex at the origin, axis −Z, length 1, base radius 1 (circumscribed: the polygon's edges lie
// outside the unit circle), closed by a cap. Counter-clockwise seen from outside.
VolumeMesh cone() {
    constexpr uint32_t kSegments = 16;
    const float r = 1.0f / std::cos(3.14159265f / kSegments);
    VolumeMesh m;
    m.positions = {0, 0, 0, 0, 0, -1};  // apex, cap centre
    for (uint32_t i = 0; i < kSegments; ++i) {
        const float a = 2.0f * 3.14159265f * static_cast<float>(i) / kSegments;
        m.positions.insert(m.positions.end(), {r * std::cos(a), r * std::sin(a), -1.0f});
    }
    for (uint32_t i = 0; i < kSegments; ++i) {
        const uint32_t a = 2 + i, b = 2 + (i + 1) % kSegments;
        m.indices.insert(m.indices.end(), {0, a, b, 1, b, a});
    }
    return m;
}

}  // namespace

bool shadowCandidate(const Scene& scene, const RenderOptions& opt, uint32_t index) {
    const Light& l = scene.lights[index];
    return opt.shadows && l.castsShadows && l.type != LightType::kPoint;  // point lights would need cube maps
}

uint64_t localMemoryNeed(const Layout& layout, const Scene& scene) {
    uint64_t need = uint64_t{layout.end} + 4096;
    for (const Texture& t : scene.textures) need += uint64_t{t.width} * t.height * 4 * 2 + 256;
    for (const Mesh& m : scene.meshes) need += m.positions.size() * kMeshVertexStride + m.indices.size() * 4 + 512;
    for (size_t i = 0; i < scene.objects.size(); ++i) need += scene.objects[i].bakedVertexLight.size() * 16 + 256;
    return need;
}

FrameResources uploadResources(gpu::RsxMemory& mem, const Scene& scene, const Layout& layout,
                               size_t localBytes) {
    FrameResources res;
    res.layout = layout;
    uint64_t at = layout.end;
    auto upload = [&](const void* data, size_t bytes, uint32_t alignment = 128) -> uint32_t {
        const uint32_t off = align(static_cast<uint32_t>(at), alignment);
        CHECK(mem.writeLocal(off, std::span(static_cast<const std::byte*>(data), bytes)));
        at = off + bytes;
        return off;
    };

    // Textures with their mip chains (box filter), level i right after level i − 1, same pitch.
    for (const Texture& t : scene.textures) {
        GpuTexture g;
        if (t.width == 0 || t.height == 0 || t.texels.size() != size_t{t.width} * t.height) {
            res.textures.push_back(g);
            continue;
        }
        g.width = t.width, g.height = t.height;
        std::vector<uint32_t> chain(t.texels);
        std::vector<uint32_t> level(t.texels);
        uint32_t w = t.width, h = t.height;
        while (w > 1 || h > 1) {
            const uint32_t nw = std::max(1u, w / 2), nh = std::max(1u, h / 2);
            std::vector<uint32_t> next(size_t{nw} * nh);
            for (uint32_t y = 0; y < nh; ++y)
                for (uint32_t x = 0; x < nw; ++x) {
                    uint32_t sum[4] = {};
                    for (uint32_t dy = 0; dy < 2; ++dy)
                        for (uint32_t dx = 0; dx < 2; ++dx) {
                            const uint32_t v = level[std::min(y * 2 + dy, h - 1) * w + std::min(x * 2 + dx, w - 1)];
                            for (int c = 0; c < 4; ++c) sum[c] += (v >> (8 * c)) & 0xFF;
                        }
                    uint32_t o = 0;
                    for (int c = 0; c < 4; ++c) o |= ((sum[c] + 2) / 4) << (8 * c);
                    next[size_t{y} * nw + x] = o;
                }
            // Each level is stored with the base level's pitch.
            for (uint32_t y = 0; y < nh; ++y) {
                chain.insert(chain.end(), next.begin() + y * nw, next.begin() + (y + 1) * nw);
                chain.insert(chain.end(), t.width - nw, 0u);
            }
            level = std::move(next);
            w = nw, h = nh;
            ++g.levels;
        }
        g.offset = upload(chain.data(), chain.size() * 4);
        res.textures.push_back(g);
    }
    // Meshes: one interleaved vertex buffer each, u32 indices.
    for (const Mesh& m : scene.meshes) {
        GpuMesh g;
        std::vector<float> v;
        v.reserve(m.positions.size() * 12);
        for (size_t i = 0; i < m.positions.size(); ++i) {
            const glm::vec3 p = m.positions[i];
            const glm::vec3 n = i < m.normals.size() ? m.normals[i] : glm::vec3(0, 1, 0);
            const glm::vec2 uv = i < m.uvs.size() ? m.uvs[i] : glm::vec2(0);
            const glm::vec4 t = i < m.tangents.size() ? m.tangents[i] : glm::vec4(1, 0, 0, 1);
            v.insert(v.end(), {p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y, t.x, t.y, t.z, t.w});
        }
        g.vertexCount = static_cast<uint32_t>(m.positions.size());
        g.indexCount = static_cast<uint32_t>(m.indices.size());
        if (!v.empty()) g.vertices = upload(v.data(), v.size() * 4);
        if (!m.indices.empty()) g.indices = upload(m.indices.data(), m.indices.size() * 4);
        res.meshes.push_back(g);
    }
    res.baked.assign(scene.objects.size(), 0);
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        const Object& o = scene.objects[i];
        if (!o.dynamic && !o.bakedVertexLight.empty()) res.baked[i] = upload(o.bakedVertexLight.data(), o.bakedVertexLight.size() * 16);
    }
    const float tri[9] = {-1, -1, 1, 3, -1, 1, -1, 3, 1};  // z = w: the far plane (the sky)
    res.fullScreenVb = upload(tri, sizeof tri);
    const VolumeMesh sphere = icosphere(), cn = cone();
    res.sphereVb = upload(sphere.positions.data(), sphere.positions.size() * 4);
    res.sphereIb = upload(sphere.indices.data(), sphere.indices.size() * 4);
    res.sphereIndices = static_cast<uint32_t>(sphere.indices.size());
    res.coneVb = upload(cn.positions.data(), cn.positions.size() * 4);
    res.coneIb = upload(cn.indices.data(), cn.indices.size() * 4);
    res.coneIndices = static_cast<uint32_t>(cn.indices.size());
    res.uploadEnd = static_cast<uint32_t>(at);
    CHECK_LE(at, localBytes);
    return res;
}

}  // namespace cf::render
