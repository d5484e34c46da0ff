// A quad in the XY plane facing +Z, [-s, s]², one material: the renderer tests' basic mesh.
#pragma once

#include "renderer/scene.h"

namespace cf::render::testing {

inline Mesh quad(float s, int material) {
    Mesh m;
    m.name = "quad";
    m.positions = {{-s, -s, 0}, {s, -s, 0}, {s, s, 0}, {-s, s, 0}};
    m.normals.assign(4, glm::vec3(0, 0, 1));
    m.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    m.tangents.assign(4, glm::vec4(1, 0, 0, 1));
    m.indices = {0, 1, 2, 0, 2, 3};
    m.material = material;
    m.computeBounds();
    return m;
}

}  // namespace cf::render::testing
