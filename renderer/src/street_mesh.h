// Building blocks of the generated street (street.cpp): a deterministic RNG, deterministic
// trigonometry, and a mesh builder that emits grids, boxes, cylinders and rocks with normals,
// UVs and tangents.
//
// Determinism: the level must come out bit-identical on every run and every machine, so nothing
// here calls libm's transcendental functions (their last bit differs between libm versions) or a
// std:: distribution (implementation-defined). Only IEEE basic operations and sqrt are used.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/scene.h"

namespace cf::render::street {

// splitmix64 (Steele, Lea & Flood): tiny, fast, and every output bit is well mixed.
class Rng {
public:
    explicit Rng(uint64_t seed) : m_state(seed) {}
    uint64_t next() {
        uint64_t z = (m_state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    // Uniform in [0, 1): the top 24 bits, exactly representable in a float.
    float unit() { return static_cast<float>(next() >> 40) * (1.0f / 16777216.0f); }
    float range(float lo, float hi) { return lo + (hi - lo) * unit(); }
    // Uniform integer in [lo, hi].
    int between(int lo, int hi) { return lo + static_cast<int>(next() % static_cast<uint64_t>(hi - lo + 1)); }
    bool chance(float p) { return unit() < p; }

private:
    uint64_t m_state;
};

// A stateless hash of a few integers, for lattice noise and per-feature variation.
uint64_t hashInts(uint64_t a, uint64_t b = 0, uint64_t c = 0);
inline float hashUnit(uint64_t a, uint64_t b = 0, uint64_t c = 0) {
    return static_cast<float>(hashInts(a, b, c) >> 40) * (1.0f / 16777216.0f);
}

constexpr float kPi = 3.14159265358979f;
float detSin(float x);
float detCos(float x);

// Rigid transforms built from detSin/detCos (glm::rotate calls libm).
glm::mat4 translation(const glm::vec3& t);
glm::mat4 rotationY(float radians);
glm::mat4 rotationX(float radians);
glm::mat4 rotationZ(float radians);

// Accumulates one mesh. Geometry is transformed by the current transform as it is added, so a
// prop can be modelled in its own frame and placed into a world-space chunk.
class MeshBuilder {
public:
    MeshBuilder() = default;
    MeshBuilder(std::string name, int material) : m_name(std::move(name)), m_material(material) {}

    void setTransform(const glm::mat4& m);

    // A planar grid from `origin` spanned by edges `du`, `dv`, split into nu × nv cells, facing
    // `normal` (the winding follows it). Texture coordinates run from uv0 by uvDu along du and
    // uvDv along dv.
    void grid(const glm::vec3& origin, const glm::vec3& du, const glm::vec3& dv, const glm::vec3& normal,
              int nu, int nv, const glm::vec2& uv0, const glm::vec2& uvDu, const glm::vec2& uvDv);
    // An axis-aligned box (in the current transform), faces split into cells of at most `cell`
    // metres, texture tiled every `uvScale` metres.
    void box(const glm::vec3& min, const glm::vec3& max, float uvScale, float cell);
    // A capped cylinder along +Y from `base`; `rings` bands up the side.
    void cylinder(const glm::vec3& base, float radius, float height, int segments, int rings, float uvScale,
                  bool caps);
    // A smooth ellipsoid (used for sandbags, drone bodies), `segments` around × `rings` up.
    void ellipsoid(const glm::vec3& center, const glm::vec3& radii, int segments, int rings, float uvScale);
    // A faceted rock: an ellipsoid with per-vertex radial jitter, flat shaded.
    void rock(const glm::vec3& center, const glm::vec3& radii, int segments, int rings, Rng& rng, float uvScale);
    // A raw triangle with its own flat normal and planar UVs (every vertex unshared).
    void flatTriangle(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, float uvScale);
    // A flat-shaded planar quad a-b-c-d, wound so that it faces `facing`.
    void quad(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, const glm::vec3& d, const glm::vec3& facing,
              float uvScale);
    // A height field y = height(x, z) over [x0, x1] × [z0, z1] in nx × nz cells, facing up, with
    // normals from central differences and UVs tiled every `uvScale` metres.
    void heightGrid(float x0, float z0, float x1, float z1, int nx, int nz, const std::function<float(float, float)>& height,
                    float uvScale);

    size_t triangleCount() const { return m_mesh.indices.size() / 3; }
    bool empty() const { return m_mesh.indices.empty(); }
    // Computes tangents (from UVs) and bounds and hands the mesh over.
    Mesh finish();

private:
    uint32_t addVertex(const glm::vec3& p, const glm::vec3& n, const glm::vec2& uv);
    void addTriangle(uint32_t a, uint32_t b, uint32_t c);

    std::string m_name;
    int m_material = 0;
    Mesh m_mesh;
    glm::mat4 m_transform{1.0f};
    glm::mat3 m_normalMatrix{1.0f};
};

}  // namespace cf::render::street
