// builtin:street's lights (street_generator.h): sodium lamps (every third a shadowed spot),
// lit windows, arcade bulbs, fires, sparks topped up to at least 100 point lights, searchlights,
// headlights, floodlights and Frankenstein muzzle flashes. Relies only on the positions the
// earlier parts recorded; adds no geometry, so it runs after the chunks are flushed.
#include <string>

#include "street_generator.h"

namespace cf::render::street {

void StreetGenerator::lights() {
    Rng rng = stream(5);
    const glm::vec3 sodium(1.0f, 0.62f, 0.28f), warm(1.0f, 0.75f, 0.45f), fireColor(1.0f, 0.45f, 0.12f);
    const glm::vec3 spark(0.65f, 0.8f, 1.0f), white(0.95f, 0.97f, 1.0f);
    int lamp = 0;
    for (const glm::mat4& world : m_lamps) {
        const glm::vec3 head(world * glm::vec4(1.3f, 5.15f, 0.0f, 1.0f));
        if (lamp % 3 == 2) {  // every third lamp has a reflector: a spot straight down
            Light& l = addLight("lamp_spot" + std::to_string(lamp), LightType::kSpot, head, sodium, 6.0f, 12.0f);
            l.direction = glm::normalize(glm::vec3(0.0f, -1.0f, 0.0f) + glm::vec3(world * glm::vec4(0.15f, 0, 0, 0)));
            l.innerCone = 0.55f, l.outerCone = 0.8f;
            l.castsShadows = (lamp % 2) == 0;
            l.minShadowSize = 0.06f;
            l.corona = true;
        } else {
            Light& l = addLight("lamp" + std::to_string(lamp), LightType::kPoint, head, sodium, 4.0f, rng.range(10.0f, 13.0f));
            l.minShadowSize = 0.08f;
            l.corona = true;
        }
        ++lamp;
    }
    for (size_t i = 0; i < m_litWindows.size() && i < 48; ++i)
        addLight("window" + std::to_string(i), LightType::kPoint, m_litWindows[i], warm, rng.range(0.8f, 1.6f), rng.range(3.5f, 6.0f));
    for (size_t i = 0; i < m_arcadeBulbs.size(); ++i)
        addLight("arcade" + std::to_string(i), LightType::kPoint, m_arcadeBulbs[i], warm, 1.5f, 5.0f);
    for (size_t i = 0; i < m_fires.size(); ++i) {
        Light& l = addLight("fire" + std::to_string(i), LightType::kPoint, m_fires[i], fireColor, rng.range(4.0f, 6.0f),
                            rng.range(6.0f, 9.0f));
        l.castsShadows = i < 2;  // the two nearest fires throw shadows
        l.minShadowSize = 0.1f;
    }
    // Sparks from broken cables and ruins; the rig tops them up so there are at least 100 point
    // lights whatever the seed's window and fire counts.
    size_t points = 0;
    for (const Light& l : m_scene.lights) points += l.type == LightType::kPoint ? 1 : 0;
    while (m_sparks.size() < 20 || points + m_sparks.size() < 104) {
        const float side = rng.chance(0.5f) ? 1.0f : -1.0f;
        m_sparks.emplace_back(side * (kFacade - 0.3f), rng.range(2.5f, 7.0f), rng.range(kStreetFar + 4.0f, kStreetNear - 4.0f));
    }
    for (size_t i = 0; i < m_sparks.size(); ++i)
        addLight("spark" + std::to_string(i), LightType::kPoint, m_sparks[i], spark, rng.range(2.0f, 4.0f), rng.range(2.0f, 3.0f));

    for (size_t i = 0; i < m_searchlights.size(); ++i) {
        const auto& [p, target] = m_searchlights[i];
        Light& l = addLight("searchlight" + std::to_string(i), LightType::kSpot, p, white, 12.0f, 22.0f);
        l.direction = glm::normalize(target - p);
        l.innerCone = 0.12f, l.outerCone = 0.2f;
        l.castsShadows = true;
        l.minShadowSize = 0.02f;
        l.casterBias = 1.5f;  // a big background light: only large casters matter
    }
    for (const glm::mat4& v : m_parkedVehicles)
        for (float x : {-0.8f, 0.8f}) {
            Light& l = addLight("headlight" + std::string(x < 0 ? "L" : "R"), LightType::kSpot, glm::vec3(v * glm::vec4(x, 1.3f, 2.7f, 1.0f)),
                                white, 8.0f, 18.0f);
            l.direction = glm::normalize(glm::vec3(v * glm::vec4(0.0f, -0.12f, 1.0f, 0.0f)));
            l.innerCone = 0.25f, l.outerCone = 0.4f;
            l.castsShadows = x < 0;
            l.minShadowSize = 0.04f;
        }
    for (int i = 0; i < 8; ++i) {  // floodlights over doorways, pointing down and out
        const float side = (i & 1) ? 1.0f : -1.0f;
        const glm::vec3 p(side * (kFacade - 0.3f), 3.4f, kStreetNear - 8.0f - 16.0f * static_cast<float>(i));
        Light& l = addLight("flood" + std::to_string(i), LightType::kSpot, p, warm, 3.0f, 8.0f);
        l.direction = glm::normalize(glm::vec3(-side * 0.5f, -1.0f, 0.0f));
        l.innerCone = 0.6f, l.outerCone = 0.9f;
        l.castsShadows = i < 2;
        l.minShadowSize = 0.05f;
    }
    // Muzzle flashes: Frankenstein lights, shadowed inside the cone and a point light outside.
    for (size_t i = 0; i < m_muzzles.size(); ++i) {
        Light& l = addLight("muzzle" + std::to_string(i), LightType::kFrankenstein, m_muzzles[i].first, {1.0f, 0.85f, 0.55f}, 10.0f, 10.0f);
        l.direction = m_muzzles[i].second;
        l.innerCone = 0.35f, l.outerCone = 0.6f;
        l.castsShadows = true;
        l.minShadowSize = 0.01f;
        l.casterBias = 0.5f;  // include small casters: the flash is right next to them
    }
}

// The particle emitters (docs/RENDERER.md "Forward pass: particles and coronas"): smoke over the
// first fires (the burning barrels and rubble), sparks showering from a broken street lamp and
// from the first broken cable, dust drifting in the air down the street. Each its own seed.
void StreetGenerator::emitters() {
    Rng rng = stream(6);
    auto add = [&](std::string name, EmitterKind kind, const glm::vec3& p) -> Emitter& {
        Emitter& e = m_scene.emitters.emplace_back();
        e.name = std::move(name);
        e.kind = kind;
        e.position = p;
        e.seed = rng.next();
        return e;
    };
    for (size_t i = 0; i < m_fires.size() && i < 4; ++i) {
        Emitter& e = add("smoke" + std::to_string(i), EmitterKind::kSmoke, m_fires[i] + glm::vec3(0.0f, 0.2f, 0.0f));
        e.extent = glm::vec3(0.2f, 0.1f, 0.2f);
        e.velocity = glm::vec3(0.35f, 0.9f, -0.1f);  // rising, drifting in a light wind
        e.spread = 0.25f;
        e.rate = 24.0f;
        e.lifetime = 4.0f;
        e.size = 0.3f;
        e.growth = 0.3f;
        e.color = glm::vec3(0.035f, 0.033f, 0.03f);  // soot
        e.opacity = 1.0f;
    }
    auto sparks = [&](std::string name, const glm::vec3& p) {
        Emitter& e = add(std::move(name), EmitterKind::kSparks, p);
        e.extent = glm::vec3(0.05f);
        e.velocity = glm::vec3(0.0f, 0.6f, 0.0f);
        e.spread = 1.6f;
        e.rate = 40.0f;
        e.lifetime = 0.7f;
        e.size = 0.035f;
        e.color = glm::vec3(3.2f, 2.4f, 1.4f);  // hot metal
    };
    if (m_lamps.size() > 1) sparks("sparks_lamp1", glm::vec3(m_lamps[1] * glm::vec4(1.3f, 5.1f, 0.0f, 1.0f)));
    if (!m_sparks.empty()) sparks("sparks_cable0", m_sparks[0]);
    Emitter& dust = add("dust", EmitterKind::kDust, glm::vec3(0.0f, 2.5f, -14.0f));
    dust.extent = glm::vec3(6.0f, 2.0f, 14.0f);
    dust.velocity = glm::vec3(0.15f, 0.02f, 0.0f);
    dust.spread = 0.05f;
    dust.rate = 40.0f;
    dust.lifetime = 5.0f;
    dust.size = 0.025f;
    dust.color = glm::vec3(0.6f, 0.55f, 0.5f);
    dust.opacity = 0.6f;
}

}  // namespace cf::render::street
