#include "particles.h"

#include <algorithm>
#include <cmath>

namespace cf::render {

namespace {

// splitmix64's finaliser: a well-mixed 64-bit hash of the emitter's seed, the particle and a term.
uint64_t mix(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}
// A number in [0, 1) for term `term` of particle `k` (24 bits: exact in a float).
float unit(uint64_t seed, uint64_t k, uint32_t term) {
    return static_cast<float>(mix(mix(seed ^ mix(k)) + term) >> 40) * (1.0f / 16777216.0f);
}
float signedUnit(uint64_t seed, uint64_t k, uint32_t term) { return unit(seed, k, term) * 2.0f - 1.0f; }

constexpr float kGravity = 9.81f;
constexpr float kSmokeDrag = 0.8f;   // 1/s: smoke loses its initial velocity and rises with the buoyancy
constexpr float kSmokeRise = 0.6f;   // m/s: buoyancy's terminal speed
constexpr float kTwoPi = 6.2831853f;

}  // namespace

uint32_t maxLiveParticles(const Emitter& e) {
    if (!(e.rate > 0.0f) || !(e.lifetime > 0.0f)) return 0;
    return static_cast<uint32_t>(std::ceil(static_cast<double>(e.rate) * e.lifetime)) + 1;
}

std::vector<Particle> simulateEmitter(const Emitter& e, double t) {
    std::vector<Particle> out;
    if (!(e.rate > 0.0f) || !(e.lifetime > 0.0f)) return out;
    // Particle k is born at k / rate; alive while 0 <= t − k / rate < lifetime. k is counted from a
    // large offset so the emitter has always been running (no start-up at t = 0).
    const double rate = e.rate, life = e.lifetime;
    const int64_t last = static_cast<int64_t>(std::floor(t * rate));
    const int64_t first = static_cast<int64_t>(std::floor((t - life) * rate)) + 1;
    out.reserve(static_cast<size_t>(std::max<int64_t>(0, last - first + 1)));
    for (int64_t k = first; k <= last; ++k) {
        const double born = static_cast<double>(k) / rate;
        const float a = static_cast<float>(t - born);  // age, s
        if (a < 0.0f || a >= e.lifetime) continue;
        const uint64_t id = static_cast<uint64_t>(k + (int64_t{1} << 40));
        const glm::vec3 offset(signedUnit(e.seed, id, 0) * e.extent.x, signedUnit(e.seed, id, 1) * e.extent.y,
                               signedUnit(e.seed, id, 2) * e.extent.z);
        const glm::vec3 v0 = e.velocity + e.spread * glm::vec3(signedUnit(e.seed, id, 3), signedUnit(e.seed, id, 4), signedUnit(e.seed, id, 5));
        const float phase = unit(e.seed, id, 6) * kTwoPi;
        const float sizeJitter = 0.75f + 0.5f * unit(e.seed, id, 7);
        const float x = a / e.lifetime;  // age fraction
        Particle p;
        p.id = id;
        p.age = x;
        switch (e.kind) {
            case EmitterKind::kSmoke: {
                // Drag on the initial velocity (closed form: v0 (1 − e^−ka) / k), the buoyant rise,
                // a slow sideways sway.
                const float drift = (1.0f - std::exp(-kSmokeDrag * a)) / kSmokeDrag;
                const glm::vec3 sway(std::sin(phase + 0.9f * a), 0.0f, std::cos(phase * 1.3f + 0.7f * a));
                p.position = e.position + offset + v0 * drift + glm::vec3(0.0f, kSmokeRise * a, 0.0f) + sway * (0.25f * x);
                p.radius = (e.size + e.growth * a) * sizeJitter;
                p.alpha = e.opacity * std::min(1.0f, x * 5.0f) * (1.0f - x);
                break;
            }
            case EmitterKind::kSparks: {
                // Ballistic: thrown out and falling.
                p.position = e.position + offset + v0 * a - glm::vec3(0.0f, 0.5f * kGravity * a * a, 0.0f);
                p.radius = e.size * sizeJitter;
                p.alpha = (1.0f - x) * (0.6f + 0.4f * std::abs(std::sin(phase + 40.0f * a)));  // flicker
                break;
            }
            case EmitterKind::kDust: {
                // Motes drifting through the volume, fading in and out.
                const glm::vec3 wander(std::sin(phase + 0.5f * a), 0.5f * std::sin(phase * 1.7f + 0.3f * a), std::cos(phase + 0.4f * a));
                p.position = e.position + offset + v0 * a + wander * 0.3f;
                p.radius = e.size * sizeJitter;
                p.alpha = e.opacity * std::sin(3.14159265f * x);
                break;
            }
        }
        if (p.alpha > 0.0f && p.radius > 0.0f) out.push_back(p);
    }
    return out;
}

Bounds emitterBounds(const Emitter& e) {
    const float life = std::max(e.lifetime, 0.0f);
    const float speed = glm::length(e.velocity) + std::sqrt(3.0f) * e.spread;
    float reach = speed * life + 0.5f;  // the sway and wander terms are under 0.5 m
    if (e.kind == EmitterKind::kSmoke) reach = speed / kSmokeDrag + kSmokeRise * life + 0.5f;
    if (e.kind == EmitterKind::kSparks) reach += 0.5f * kGravity * life * life;
    const float radius = (e.size + std::max(e.growth, 0.0f) * life) * 1.25f;
    Bounds b;
    b.extend(e.position - e.extent - glm::vec3(reach + radius));
    b.extend(e.position + e.extent + glm::vec3(reach + radius));
    return b;
}

}  // namespace cf::render
