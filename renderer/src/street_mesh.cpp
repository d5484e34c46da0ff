#include "street_mesh.h"

#include <algorithm>
#include <cmath>

#include "tangents.h"

namespace cf::render::street {

uint64_t hashInts(uint64_t a, uint64_t b, uint64_t c) {
    Rng r(a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full ^
          (c + 0x165667B19E3779F9ull) * 0xD6E8FEB86659FD93ull);
    return r.next();
}

namespace {
// sin on [-π/2, π/2] by its Taylor series to x^15, in double (error < 1e-11 there).
double sinKernel(double x) {
    const double x2 = x * x;
    double term = x, sum = x;
    for (int k = 1; k <= 7; ++k) {
        term *= -x2 / static_cast<double>((2 * k) * (2 * k + 1));
        sum += term;
    }
    return sum;
}
}  // namespace

float detSin(float x) {
    constexpr double kTwoPi = 6.283185307179586;
    constexpr double kHalfPi = 1.5707963267948966;
    double r = static_cast<double>(x);
    r -= kTwoPi * std::nearbyint(r / kTwoPi);  // [-π, π]
    if (r > kHalfPi) r = 2.0 * kHalfPi - r;     // sin(π − x) = sin(x)
    else if (r < -kHalfPi) r = -2.0 * kHalfPi - r;
    return static_cast<float>(sinKernel(r));
}

float detCos(float x) { return detSin(x + kPi * 0.5f); }

glm::mat4 translation(const glm::vec3& t) {
    glm::mat4 m(1.0f);
    m[3] = glm::vec4(t, 1.0f);
    return m;
}

glm::mat4 rotationY(float a) {
    const float c = detCos(a), s = detSin(a);
    glm::mat4 m(1.0f);
    m[0] = glm::vec4(c, 0, -s, 0);
    m[2] = glm::vec4(s, 0, c, 0);
    return m;
}

glm::mat4 rotationX(float a) {
    const float c = detCos(a), s = detSin(a);
    glm::mat4 m(1.0f);
    m[1] = glm::vec4(0, c, s, 0);
    m[2] = glm::vec4(0, -s, c, 0);
    return m;
}

glm::mat4 rotationZ(float a) {
    const float c = detCos(a), s = detSin(a);
    glm::mat4 m(1.0f);
    m[0] = glm::vec4(c, s, 0, 0);
    m[1] = glm::vec4(-s, c, 0, 0);
    return m;
}

void MeshBuilder::setTransform(const glm::mat4& m) {
    m_transform = m;
    m_normalMatrix = glm::transpose(glm::inverse(glm::mat3(m)));
}

uint32_t MeshBuilder::addVertex(const glm::vec3& p, const glm::vec3& n, const glm::vec2& uv) {
    m_mesh.positions.push_back(glm::vec3(m_transform * glm::vec4(p, 1.0f)));
    m_mesh.normals.push_back(glm::normalize(m_normalMatrix * n));
    m_mesh.uvs.push_back(uv);
    return static_cast<uint32_t>(m_mesh.positions.size() - 1);
}

void MeshBuilder::addTriangle(uint32_t a, uint32_t b, uint32_t c) {
    m_mesh.indices.insert(m_mesh.indices.end(), {a, b, c});
}

void MeshBuilder::grid(const glm::vec3& origin, const glm::vec3& du, const glm::vec3& dv, const glm::vec3& normal,
                       int nu, int nv, const glm::vec2& uv0, const glm::vec2& uvDu, const glm::vec2& uvDv) {
    nu = std::max(nu, 1), nv = std::max(nv, 1);
    const glm::vec3 n = glm::normalize(normal);
    const uint32_t first = static_cast<uint32_t>(m_mesh.positions.size());
    for (int j = 0; j <= nv; ++j) {
        const float t = static_cast<float>(j) / static_cast<float>(nv);
        for (int i = 0; i <= nu; ++i) {
            const float s = static_cast<float>(i) / static_cast<float>(nu);
            addVertex(origin + du * s + dv * t, n, uv0 + uvDu * s + uvDv * t);
        }
    }
    // Counter-clockwise seen from the side the normal points to.
    const bool flip = glm::dot(glm::cross(du, dv), n) < 0.0f;
    const uint32_t row = static_cast<uint32_t>(nu + 1);
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            const uint32_t a = first + static_cast<uint32_t>(j) * row + static_cast<uint32_t>(i);
            const uint32_t b = a + 1, c = a + row + 1, d = a + row;
            if (flip) addTriangle(a, c, b), addTriangle(a, d, c);
            else addTriangle(a, b, c), addTriangle(a, c, d);
        }
}

void MeshBuilder::box(const glm::vec3& mn, const glm::vec3& mx, float uvScale, float cell) {
    const glm::vec3 e = mx - mn;
    const auto cells = [cell](float len) { return std::max(1, static_cast<int>(std::ceil(len / cell - 1e-3f))); };
    const float k = 1.0f / uvScale;
    // Each side face: u runs to the right and v downwards as seen from outside, so textures are
    // upright and not mirrored.
    grid({mx.x, mx.y, mx.z}, {0, 0, -e.z}, {0, -e.y, 0}, {1, 0, 0}, cells(e.z), cells(e.y), {0, 0}, {e.z * k, 0}, {0, e.y * k});
    grid({mn.x, mx.y, mn.z}, {0, 0, e.z}, {0, -e.y, 0}, {-1, 0, 0}, cells(e.z), cells(e.y), {0, 0}, {e.z * k, 0}, {0, e.y * k});
    grid({mn.x, mx.y, mx.z}, {e.x, 0, 0}, {0, -e.y, 0}, {0, 0, 1}, cells(e.x), cells(e.y), {0, 0}, {e.x * k, 0}, {0, e.y * k});
    grid({mx.x, mx.y, mn.z}, {-e.x, 0, 0}, {0, -e.y, 0}, {0, 0, -1}, cells(e.x), cells(e.y), {0, 0}, {e.x * k, 0}, {0, e.y * k});
    grid({mn.x, mx.y, mn.z}, {e.x, 0, 0}, {0, 0, e.z}, {0, 1, 0}, cells(e.x), cells(e.z), {0, 0}, {e.x * k, 0}, {0, e.z * k});
    grid({mn.x, mn.y, mx.z}, {e.x, 0, 0}, {0, 0, -e.z}, {0, -1, 0}, cells(e.x), cells(e.z), {0, 0}, {e.x * k, 0}, {0, e.z * k});
}

void MeshBuilder::cylinder(const glm::vec3& base, float radius, float height, int segments, int rings, float uvScale,
                           bool caps) {
    segments = std::max(segments, 3), rings = std::max(rings, 1);
    const float k = 1.0f / uvScale;
    const float circumference = 2.0f * kPi * radius;
    const uint32_t first = static_cast<uint32_t>(m_mesh.positions.size());
    for (int j = 0; j <= rings; ++j) {
        const float y = height * static_cast<float>(j) / static_cast<float>(rings);
        for (int i = 0; i <= segments; ++i) {
            const float a = 2.0f * kPi * static_cast<float>(i) / static_cast<float>(segments);
            const glm::vec3 d(detCos(a), 0.0f, -detSin(a));
            addVertex(base + d * radius + glm::vec3(0, y, 0), d,
                      {circumference * k * static_cast<float>(i) / static_cast<float>(segments), -y * k});
        }
    }
    const uint32_t row = static_cast<uint32_t>(segments + 1);
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < segments; ++i) {
            const uint32_t a = first + static_cast<uint32_t>(j) * row + static_cast<uint32_t>(i);
            addTriangle(a, a + 1, a + row + 1), addTriangle(a, a + row + 1, a + row);
        }
    if (!caps) return;
    for (int top = 0; top < 2; ++top) {
        const glm::vec3 n(0.0f, top ? 1.0f : -1.0f, 0.0f);
        const glm::vec3 c = base + glm::vec3(0, top ? height : 0.0f, 0);
        const uint32_t centre = addVertex(c, n, {0.5f, 0.5f});
        for (int i = 0; i <= segments; ++i) {
            const float a = 2.0f * kPi * static_cast<float>(i) / static_cast<float>(segments);
            const glm::vec3 d(detCos(a), 0.0f, -detSin(a));
            addVertex(c + d * radius, n, glm::vec2(0.5f) + glm::vec2(d.x, d.z) * (radius * k));
        }
        for (int i = 0; i < segments; ++i) {
            const uint32_t a = centre + 1 + static_cast<uint32_t>(i);
            if (top) addTriangle(centre, a, a + 1);
            else addTriangle(centre, a + 1, a);
        }
    }
}

void MeshBuilder::ellipsoid(const glm::vec3& center, const glm::vec3& radii, int segments, int rings, float uvScale) {
    segments = std::max(segments, 3), rings = std::max(rings, 2);
    const float k = 1.0f / uvScale;
    const float around = 2.0f * kPi * (radii.x + radii.z) * 0.5f, up = kPi * radii.y;
    const uint32_t first = static_cast<uint32_t>(m_mesh.positions.size());
    for (int j = 0; j <= rings; ++j) {
        const float phi = kPi * static_cast<float>(j) / static_cast<float>(rings);
        for (int i = 0; i <= segments; ++i) {
            const float theta = 2.0f * kPi * static_cast<float>(i) / static_cast<float>(segments);
            const glm::vec3 d(detSin(phi) * detCos(theta), detCos(phi), -detSin(phi) * detSin(theta));
            addVertex(center + d * radii, d / radii,
                      {around * k * static_cast<float>(i) / static_cast<float>(segments),
                       up * k * static_cast<float>(j) / static_cast<float>(rings)});
        }
    }
    const uint32_t row = static_cast<uint32_t>(segments + 1);
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < segments; ++i) {
            const uint32_t a = first + static_cast<uint32_t>(j) * row + static_cast<uint32_t>(i);
            // Ring j runs top to bottom; skip the zero-area half of each quad at the poles.
            if (j != 0) addTriangle(a, a + row, a + 1);
            if (j != rings - 1) addTriangle(a + 1, a + row, a + row + 1);
        }
}

void MeshBuilder::rock(const glm::vec3& center, const glm::vec3& radii, int segments, int rings, Rng& rng,
                       float uvScale) {
    segments = std::max(segments, 3), rings = std::max(rings, 2);
    // One jittered point per lattice vertex (one per pole), so the faceted surface stays closed.
    std::vector<glm::vec3> points;
    points.reserve(static_cast<size_t>((rings + 1) * segments));
    for (int j = 0; j <= rings; ++j) {
        const float phi = kPi * static_cast<float>(j) / static_cast<float>(rings);
        const float poleJitter = rng.range(0.75f, 1.2f);
        for (int i = 0; i < segments; ++i) {
            const float theta = 2.0f * kPi * (static_cast<float>(i) + 0.5f * static_cast<float>(j & 1)) /
                                static_cast<float>(segments);
            const glm::vec3 d(detSin(phi) * detCos(theta), detCos(phi), -detSin(phi) * detSin(theta));
            const float jitter = (j == 0 || j == rings) ? poleJitter : rng.range(0.7f, 1.25f);
            points.push_back(center + d * radii * jitter);
        }
    }
    const auto at = [&](int j, int i) -> const glm::vec3& {
        if (j == 0 || j == rings) i = 0;
        return points[static_cast<size_t>(j * segments + (i % segments))];
    };
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < segments; ++i) {
            if (j != 0) flatTriangle(at(j, i), at(j + 1, i), at(j, i + 1), uvScale);
            if (j != rings - 1) flatTriangle(at(j, i + 1), at(j + 1, i), at(j + 1, i + 1), uvScale);
        }
}

void MeshBuilder::flatTriangle(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, float uvScale) {
    const glm::vec3 cr = glm::cross(b - a, c - a);
    const float len = glm::length(cr);
    if (!(len > 1e-12f)) return;  // degenerate: nothing to see, and no normal to give it
    const glm::vec3 n = cr / len;
    const glm::vec3 an = glm::abs(n);
    const float k = 1.0f / uvScale;
    // Planar projection along the dominant axis.
    const auto uv = [&](const glm::vec3& p) -> glm::vec2 {
        if (an.y >= an.x && an.y >= an.z) return {p.x * k, p.z * k};
        if (an.x >= an.z) return {p.z * k, -p.y * k};
        return {p.x * k, -p.y * k};
    };
    const uint32_t i = addVertex(a, n, uv(a));
    addVertex(b, n, uv(b));
    addVertex(c, n, uv(c));
    addTriangle(i, i + 1, i + 2);
}

void MeshBuilder::quad(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, const glm::vec3& d,
                       const glm::vec3& facing, float uvScale) {
    if (glm::dot(glm::cross(b - a, c - a) + glm::cross(c - a, d - a), facing) >= 0.0f)
        flatTriangle(a, b, c, uvScale), flatTriangle(a, c, d, uvScale);
    else
        flatTriangle(a, c, b, uvScale), flatTriangle(a, d, c, uvScale);
}

void MeshBuilder::heightGrid(float x0, float z0, float x1, float z1, int nx, int nz,
                             const std::function<float(float, float)>& height, float uvScale) {
    nx = std::max(nx, 1), nz = std::max(nz, 1);
    const float dx = (x1 - x0) / static_cast<float>(nx), dz = (z1 - z0) / static_cast<float>(nz);
    const float k = 1.0f / uvScale;
    const uint32_t first = static_cast<uint32_t>(m_mesh.positions.size());
    for (int j = 0; j <= nz; ++j) {
        const float z = z0 + dz * static_cast<float>(j);
        for (int i = 0; i <= nx; ++i) {
            const float x = x0 + dx * static_cast<float>(i);
            const float e = 0.5f * std::min(std::abs(dx), std::abs(dz));
            const glm::vec3 n(height(x - e, z) - height(x + e, z), 2.0f * e, height(x, z - e) - height(x, z + e));
            addVertex({x, height(x, z), z}, n, {x * k, z * k});
        }
    }
    // Seen from above, +x then +z turns clockwise: the grid order faces down unless one axis runs backwards.
    const bool flip = (dx > 0.0f) == (dz > 0.0f);
    const uint32_t row = static_cast<uint32_t>(nx + 1);
    for (int j = 0; j < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            const uint32_t a = first + static_cast<uint32_t>(j) * row + static_cast<uint32_t>(i);
            const uint32_t b = a + 1, c = a + row + 1, d = a + row;
            if (flip) addTriangle(a, c, b), addTriangle(a, d, c);
            else addTriangle(a, b, c), addTriangle(a, c, d);
        }
}

Mesh MeshBuilder::finish() {
    Mesh& m = m_mesh;
    m.name = m_name;
    m.material = m_material;
    computeTangents(m);  // glTF's convention (tangents.h)
    m.computeBounds();
    Mesh out = std::move(m_mesh);
    m_mesh = Mesh{};
    return out;
}

}  // namespace cf::render::street
