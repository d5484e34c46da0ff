#include "frame_view.h"

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace cf::render {

Frustum Frustum::from(const glm::mat4& vp, bool infiniteFar) {
    Frustum f;
    const glm::mat4 t = glm::transpose(vp);
    f.planes[f.count++] = t[3] + t[0];
    f.planes[f.count++] = t[3] - t[0];
    f.planes[f.count++] = t[3] + t[1];
    f.planes[f.count++] = t[3] - t[1];
    f.planes[f.count++] = t[3] + t[2];
    if (!infiniteFar) f.planes[f.count++] = t[3] - t[2];
    return f;
}

bool Frustum::visible(const Bounds& b) const {
    if (b.empty()) return false;
    for (int i = 0; i < count; ++i) {
        const glm::vec4& p = planes[i];
        const glm::vec3 v(p.x >= 0 ? b.max.x : b.min.x, p.y >= 0 ? b.max.y : b.min.y, p.z >= 0 ? b.max.z : b.min.z);
        if (glm::dot(glm::vec3(p), v) + p.w < 0) return false;
    }
    return true;
}

glm::mat4 projection(const Camera& c, float viewportAspect) {
    const float aspect = c.aspect > 0 ? c.aspect : viewportAspect;
    if (!c.perspective) {
        const float zfar = c.zfar > c.znear ? c.zfar : c.znear + 1000.0f;
        return glm::ortho(-c.xmag, c.xmag, -c.ymag, c.ymag, c.znear, zfar);
    }
    if (c.zfar <= 0) return glm::infinitePerspective(c.yfov, aspect, c.znear);
    return glm::perspective(c.yfov, aspect, c.znear, c.zfar);
}

FrameView FrameView::from(const Camera& camera, uint32_t width, uint32_t height, uint64_t frame, const FrameView* previous) {
    FrameView v;
    v.frame = frame;
    const float aspect = static_cast<float>(width) / static_cast<float>(height);
    v.view = glm::inverse(camera.world);
    v.proj = projection(camera, aspect);
    v.invProj = glm::inverse(v.proj);
    v.viewProj = v.proj * v.view;
    // The camera's history: last frame's view-projection when the last frame rendered was this
    // one's predecessor; otherwise a still camera (motion comes from moving objects only).
    const bool history = previous && previous->frame + 1 == frame;
    v.prevViewProj = history ? previous->viewProj : v.viewProj;
    v.eye = glm::vec3(camera.world[3]);
    v.znear = camera.znear;
    v.frustum = Frustum::from(v.viewProj, camera.perspective && camera.zfar <= 0);
    const float ty = std::tan((camera.perspective ? camera.yfov : 1.0f) * 0.5f);
    const float a = camera.aspect > 0 ? camera.aspect : aspect;
    v.diagonalFov = 2.0f * std::atan(ty * std::sqrt(1.0f + a * a));
    return v;
}

}  // namespace cf::render
