#include "renderer/scene.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace cf::render {

Bounds Bounds::transformed(const glm::mat4& m) const {
    Bounds out;
    if (empty()) return out;
    for (int i = 0; i < 8; ++i) {
        const glm::vec3 c((i & 1) ? max.x : min.x, (i & 2) ? max.y : min.y, (i & 4) ? max.z : min.z);
        out.extend(glm::vec3(m * glm::vec4(c, 1.0f)));
    }
    return out;
}

void Mesh::computeBounds() {
    bounds = Bounds{};
    for (const glm::vec3& p : positions) bounds.extend(p);
}

const char* lightTypeName(LightType t) {
    switch (t) {
        case LightType::kPoint: return "point";
        case LightType::kSpot: return "spot";
        case LightType::kFrankenstein: return "frankenstein";
    }
    return "?";
}

const char* emitterKindName(EmitterKind k) {
    switch (k) {
        case EmitterKind::kSmoke: return "smoke";
        case EmitterKind::kSparks: return "sparks";
        case EmitterKind::kDust: return "dust";
    }
    return "?";
}

Bounds Scene::worldBounds() const {
    Bounds b;
    for (size_t i = 0; i < objects.size(); ++i) {
        const Object& o = objects[i];
        if (o.mesh < 0 || static_cast<size_t>(o.mesh) >= meshes.size()) continue;
        b.extend(meshes[static_cast<size_t>(o.mesh)].bounds.transformed(o.world));
    }
    return b;
}

glm::mat4 Scene::objectWorld(size_t i, double t) const {
    const Object& o = objects[i];
    if (!o.dynamic) return o.world;
    const Motion& m = o.motion;
    const float s = static_cast<float>(std::sin(2.0 * M_PI * m.frequency * t + m.phase));
    glm::mat4 w = glm::translate(glm::mat4(1.0f), m.amplitude * s) * o.world;
    if (m.spin != 0.0f) w = w * glm::rotate(glm::mat4(1.0f), static_cast<float>(m.spin * t), glm::normalize(m.spinAxis));
    return w;
}

SH9 Scene::probeLight(size_t i, const glm::mat4& world, float* sunVisibility) const {
    const Object& o = objects[i];
    if (probes.sh.empty()) {
        if (sunVisibility) *sunVisibility = o.sunVisibility;
        return o.sh;
    }
    return probes.sample(meshes[static_cast<size_t>(o.mesh)].bounds.transformed(world).center(), sunVisibility);
}

size_t Scene::triangleCount() const {
    size_t n = 0;
    for (const Object& o : objects)
        if (o.mesh >= 0 && static_cast<size_t>(o.mesh) < meshes.size()) n += meshes[static_cast<size_t>(o.mesh)].triangleCount();
    return n;
}

namespace {
// Real SH basis, bands 0..2.
std::array<float, 9> shBasis(const glm::vec3& d) {
    return {0.282095f,
            0.488603f * d.y, 0.488603f * d.z, 0.488603f * d.x,
            1.092548f * d.x * d.y, 1.092548f * d.y * d.z, 0.315392f * (3.0f * d.z * d.z - 1.0f),
            1.092548f * d.x * d.z, 0.546274f * (d.x * d.x - d.y * d.y)};
}
}  // namespace

void shAddRadiance(SH9& sh, const glm::vec3& d, const glm::vec3& c, float w) {
    const auto b = shBasis(d);
    for (int i = 0; i < 9; ++i) sh[static_cast<size_t>(i)] += c * (b[static_cast<size_t>(i)] * w);
}

glm::vec3 shIrradiance(const SH9& sh, const glm::vec3& n) {
    // Convolution with the clamped cosine: band factors π, 2π/3, π/4.
    constexpr float a0 = 3.141593f, a1 = 2.094395f, a2 = 0.785398f;
    const auto b = shBasis(n);
    glm::vec3 e = sh[0] * (a0 * b[0]);
    for (int i = 1; i < 4; ++i) e += sh[static_cast<size_t>(i)] * (a1 * b[static_cast<size_t>(i)]);
    for (int i = 4; i < 9; ++i) e += sh[static_cast<size_t>(i)] * (a2 * b[static_cast<size_t>(i)]);
    return glm::max(e, glm::vec3(0.0f));
}

SH9 ProbeGrid::sample(const glm::vec3& p, float* sun) const {
    SH9 out{};
    if (sun) *sun = 1.0f;
    if (dims.x <= 0 || dims.y <= 0 || dims.z <= 0 || sh.size() != static_cast<size_t>(dims.x * dims.y * dims.z)) return out;
    const glm::vec3 extent = glm::max(bounds.max - bounds.min, glm::vec3(1e-6f));
    const glm::vec3 g = glm::clamp((p - bounds.min) / extent, glm::vec3(0.0f), glm::vec3(1.0f)) * glm::vec3(dims - 1);
    const glm::ivec3 i0 = glm::min(glm::ivec3(glm::floor(g)), glm::max(dims - 2, glm::ivec3(0)));
    const glm::vec3 f = g - glm::vec3(i0);
    float vis = 0.0f;
    for (int c = 0; c < 8; ++c) {
        const glm::ivec3 o(c & 1, (c >> 1) & 1, (c >> 2) & 1);
        const glm::ivec3 q = glm::min(i0 + o, dims - 1);
        const float w = (o.x ? f.x : 1 - f.x) * (o.y ? f.y : 1 - f.y) * (o.z ? f.z : 1 - f.z);
        const size_t idx = static_cast<size_t>((q.z * dims.y + q.y) * dims.x + q.x);
        for (size_t k = 0; k < 9; ++k) out[k] += sh[idx][k] * w;
        if (idx < sunVisibility.size()) vis += sunVisibility[idx] * w;
        else vis += w;
    }
    if (sun) *sun = vis;
    return out;
}

bool Scene::transparent(size_t i) const {
    if (i >= objects.size() || objects[i].mesh < 0 || static_cast<size_t>(objects[i].mesh) >= meshes.size()) return false;
    const int m = meshes[static_cast<size_t>(objects[i].mesh)].material;
    return m >= 0 && static_cast<size_t>(m) < materials.size() && materials[static_cast<size_t>(m)].blend;
}

Camera framingCamera(const Scene& scene) {
    Camera c;
    c.name = "framing";
    Bounds b = scene.worldBounds();
    if (b.empty()) b.extend(glm::vec3(-1.0f)), b.extend(glm::vec3(1.0f));
    const glm::vec3 center = b.center();
    const float r = std::max(b.radius(), 1e-3f);
    c.yfov = 0.8f;
    const float dist = r / std::sin(c.yfov * 0.5f);
    const glm::vec3 dir = glm::normalize(glm::vec3(0.0f, 0.35f, 1.0f));  // from the front, a little above
    const glm::vec3 eye = center + dir * dist;
    c.world = glm::inverse(glm::lookAt(eye, center, glm::vec3(0.0f, 1.0f, 0.0f)));
    c.znear = std::max(dist - r * 1.5f, dist * 0.01f);
    c.zfar = dist + r * 1.5f;
    return c;
}

}  // namespace cf::render
