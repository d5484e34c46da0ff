// The particle emitters' simulation (docs/RENDERER.md "Forward pass: particles and coronas"):
// closed form in (seed, scene time), so any SPU, any job order and any frame history gives the
// same particles.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/scene.h"

namespace cf::render {

struct Particle {
    uint64_t id = 0;        // the birth index k (born at k / rate)
    glm::vec3 position{0};  // world
    float radius = 0;       // m
    float alpha = 0;        // coverage (smoke, dust) or brightness (sparks), [0, 1]
    float age = 0;          // fraction of the lifetime, [0, 1)
};

// The most particles `e` has alive at once: ceil(rate · lifetime) + 1.
uint32_t maxLiveParticles(const Emitter& e);

// Emitter `e`'s live particles at scene time `t`, oldest first (in birth order). Depends only on
// the emitter and t.
std::vector<Particle> simulateEmitter(const Emitter& e, double t);

// A box holding every particle `e` can ever have (its birth box and how far a particle travels
// in its lifetime, plus its largest radius): culling the whole emitter.
Bounds emitterBounds(const Emitter& e);

}  // namespace cf::render
