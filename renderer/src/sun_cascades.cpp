#include "sun_cascades.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cf::render {

std::vector<float> cascadeSplits(uint32_t count, float znear, float distance, float lambda) {
    std::vector<float> z(count + 1);
    const double n = znear, f = std::max(distance, znear * 1.001f);
    for (uint32_t i = 0; i <= count; ++i) {
        const double t = static_cast<double>(i) / count;
        const double logSplit = n * std::pow(f / n, t), uniform = n + (f - n) * t;
        z[i] = static_cast<float>(lambda * logSplit + (1.0 - lambda) * uniform);
    }
    z.front() = znear;
    z.back() = static_cast<float>(f);
    return z;
}

LightAxes sunAxes(const glm::vec3& towardsSun) {
    const glm::vec3 forward = -glm::normalize(towardsSun);
    const glm::vec3 ref = std::abs(forward.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    const glm::vec3 right = glm::normalize(glm::cross(forward, ref));
    const glm::vec3 up = glm::cross(right, forward);
    return {right, up, forward};
}

glm::mat4 CascadeFit::worldToClip() const {
    // x_clip = (axes[0] · p − origin.x) / (texel · mapSize / 2) − 1, likewise y; z = (axes[2] · p −
    // depthMin) / depthRange. glm is column-major: m[column][row].
    const float sx = 2.0f / (texel * static_cast<float>(mapSize));
    glm::mat4 m(0.0f);
    for (int c = 0; c < 3; ++c) {
        m[c][0] = axes[0][c] * sx;
        m[c][1] = axes[1][c] * sx;
        m[c][2] = axes[2][c] / depthRange;
    }
    m[3][0] = -origin.x * sx - 1.0f;
    m[3][1] = -origin.y * sx - 1.0f;
    m[3][2] = -depthMin / depthRange;
    m[3][3] = 1.0f;
    return m;
}

namespace {

// The slice's 8 corners in world space.
std::array<glm::vec3, 8> sliceCorners(const Camera& camera, float aspect, float zNear, float zFar) {
    std::array<glm::vec3, 8> out;
    const float a = camera.aspect > 0 ? camera.aspect : aspect;
    const float ty = std::tan(camera.yfov * 0.5f);
    int k = 0;
    for (float d : {zNear, zFar}) {
        const float hy = camera.perspective ? d * ty : camera.ymag;
        const float hx = camera.perspective ? d * ty * a : camera.xmag;
        for (float sy : {-1.0f, 1.0f})
            for (float sx : {-1.0f, 1.0f}) out[k++] = glm::vec3(camera.world * glm::vec4(sx * hx, sy * hy, -d, 1.0f));
    }
    return out;
}

// The smallest power of two ≥ v (v > 0).
float pow2Ceil(float v) {
    float p = std::exp2(std::ceil(std::log2(v)));
    while (p < v) p *= 2.0f;
    return p;
}

}  // namespace

CascadeFit fitCascade(const Camera& camera, float aspect, float zNear, float zFar, const glm::vec3& towardsSun,
                      const Bounds& sceneBounds, uint32_t mapSize, bool stable) {
    CascadeFit c;
    c.zNear = zNear;
    c.zFar = zFar;
    c.mapSize = mapSize;
    const float S = static_cast<float>(mapSize);
    const glm::vec3 eye(camera.world[3]);
    const glm::vec3 forward = -glm::normalize(glm::vec3(camera.world[2]));

    if (stable) {
        c.axes = sunAxes(towardsSun);
        // The slice's corners lie at half-diagonal a (near) and b (far) from the view axis; the
        // sphere through both rings has its centre on the axis at z*, clamped into the slice.
        const float ar = camera.aspect > 0 ? camera.aspect : aspect;
        const float ty = std::tan(camera.yfov * 0.5f);
        const float diag = std::sqrt(1.0f + ar * ar);
        const float a = camera.perspective ? zNear * ty * diag : std::hypot(camera.xmag, camera.ymag);
        const float b = camera.perspective ? zFar * ty * diag : a;
        const float n = zNear, f = zFar;
        const float z = std::clamp((b * b - a * a + f * f - n * n) / (2.0f * (f - n)), n, f);
        c.radius = std::max(std::sqrt(a * a + (z - n) * (z - n)), std::sqrt(b * b + (f - z) * (f - z)));
        c.centre = eye + forward * z;
        // Two texels of margin: the snapped map still covers the sphere.
        c.texel = pow2Ceil(2.0f * c.radius / (S - 2.0f));
        const float cx = glm::dot(c.axes[0], c.centre), cy = glm::dot(c.axes[1], c.centre);
        c.origin = {std::floor(cx / c.texel) * c.texel - S / 2 * c.texel, std::floor(cy / c.texel) * c.texel - S / 2 * c.texel};
    } else {
        // Axes that turn with the camera, a tight square around the slice's corners, no snapping.
        const glm::vec3 lf = -glm::normalize(towardsSun);
        glm::vec3 up = forward - lf * glm::dot(forward, lf);
        if (glm::length(up) < 1e-4f) up = std::abs(lf.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        up = glm::normalize(up - lf * glm::dot(up, lf));
        c.axes = {glm::normalize(glm::cross(up, lf)), up, lf};
        glm::vec2 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
        for (const glm::vec3& p : sliceCorners(camera, aspect, zNear, zFar)) {
            const glm::vec2 q(glm::dot(c.axes[0], p), glm::dot(c.axes[1], p));
            lo = glm::min(lo, q);
            hi = glm::max(hi, q);
        }
        const float extent = std::max(hi.x - lo.x, hi.y - lo.y);
        c.texel = extent / S;
        c.origin = lo;
        c.radius = extent * 0.5f * std::sqrt(2.0f);
        const glm::vec2 mid = (lo + hi) * 0.5f;
        c.centre = c.axes[0] * mid.x + c.axes[1] * mid.y + c.axes[2] * glm::dot(c.axes[2], eye + forward * (0.5f * (zNear + zFar)));
    }

    // Depth: the scene's extent along the light, fixed for the run, with a margin.
    float dlo = std::numeric_limits<float>::max(), dhi = -std::numeric_limits<float>::max();
    for (int i = 0; i < 8; ++i) {
        const glm::vec3 p((i & 1) ? sceneBounds.max.x : sceneBounds.min.x, (i & 2) ? sceneBounds.max.y : sceneBounds.min.y,
                          (i & 4) ? sceneBounds.max.z : sceneBounds.min.z);
        const float d = glm::dot(c.axes[2], p);
        dlo = std::min(dlo, d), dhi = std::max(dhi, d);
    }
    if (!(dhi > dlo)) dlo = -1.0f, dhi = 1.0f;
    const float margin = 0.01f * (dhi - dlo) + 0.1f;
    c.depthMin = dlo - margin;
    c.depthRange = (dhi - dlo) + 2.0f * margin;
    return c;
}

}  // namespace cf::render
