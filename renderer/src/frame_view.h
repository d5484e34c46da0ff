// The camera's view of one frame (docs/RENDERER.md): its matrices, frustum and field of view,
// computed once on the PPU before the frame's jobs are written and read by every pass's jobs.
#pragma once

#include <cstdint>

#include <glm/glm.hpp>

#include "renderer/scene.h"

namespace cf::render {

// Frustum planes (Gribb & Hartmann) of a view-projection; the far plane is left out when the
// projection has none.
struct Frustum {
    glm::vec4 planes[6];
    int count = 0;
    static Frustum from(const glm::mat4& vp, bool infiniteFar);
    bool visible(const Bounds& b) const;
};

glm::mat4 projection(const Camera& c, float viewportAspect);

struct FrameView {
    uint64_t frame = 0;  // the frame this view is for
    glm::mat4 view{1}, proj{1}, invProj{1}, viewProj{1};
    // The previous frame's view-projection (RT2's motion vectors carry the camera's motion with
    // it); this frame's own when there is no previous frame.
    glm::mat4 prevViewProj{1};
    glm::vec3 eye{0};
    float diagonalFov = 1.0f;   // the light passes' and the casters' screen sizes are fractions of it
    float znear = 0.1f;
    Frustum frustum;

    // `camera` rendered into a `width` × `height` viewport for frame `frame`. `previous`: the
    // view the renderer computed for its last frame, if any. Only frame − 1's counts as history:
    // without it (the first frame of a run, or frames rendered out of order) prevViewProj is
    // this frame's viewProj, so static geometry has no motion.
    static FrameView from(const Camera& camera, uint32_t width, uint32_t height, uint64_t frame = 0,
                          const FrameView* previous = nullptr);
};

}  // namespace cf::render
