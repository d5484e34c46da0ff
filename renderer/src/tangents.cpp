// Per-vertex tangents from the UV gradients, glTF's handedness (tangents.h). Trusts its caller
// for one unit normal per position and indices below the vertex count; degenerate UVs, missing
// UVs and non-finite gradients fall back to an arbitrary perpendicular.
#include "tangents.h"

#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace cf::render {

void computeTangents(Mesh& m) {
    // Per-vertex tangents from the UV gradients (Lengyel): s = dP/du, t = dP/dv per triangle.
    const size_t n = m.positions.size();
    std::vector<glm::vec3> sdir(n, glm::vec3(0.0f)), tdir(n, glm::vec3(0.0f));
    if (!m.uvs.empty()) {
        for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
            const uint32_t i0 = m.indices[t], i1 = m.indices[t + 1], i2 = m.indices[t + 2];
            const glm::vec3 e1 = m.positions[i1] - m.positions[i0], e2 = m.positions[i2] - m.positions[i0];
            const glm::vec2 w1 = m.uvs[i1] - m.uvs[i0], w2 = m.uvs[i2] - m.uvs[i0];
            const float det = w1.x * w2.y - w2.x * w1.y;
            if (!(std::abs(det) > 1e-12f)) continue;
            const float r = 1.0f / det;
            const glm::vec3 s = (e1 * w2.y - e2 * w1.y) * r, tv = (e2 * w1.x - e1 * w2.x) * r;
            for (uint32_t i : {i0, i1, i2}) sdir[i] += s, tdir[i] += tv;
        }
    }
    m.tangents.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const glm::vec3& nn = m.normals[i];
        glm::vec3 t = sdir[i] - nn * glm::dot(nn, sdir[i]);
        const float t2 = glm::dot(t, t);
        if (!(t2 > 1e-16f) || !std::isfinite(t2))
            t = glm::cross(std::abs(nn.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0), nn);
        t = glm::normalize(t);
        // glTF: B = cross(N, T) · w points towards decreasing v, against dP/dv.
        const float w = glm::dot(glm::cross(nn, t), tdir[i]) > 0.0f ? -1.0f : 1.0f;
        m.tangents[i] = glm::vec4(t, w);
    }
}

}  // namespace cf::render
