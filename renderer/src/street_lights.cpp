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
        } else {
            Light& l = addLight("lamp" + std::to_string(lamp), LightType::kPoint, head, sodium, 4.0f, rng.range(10.0f, 13.0f));
            l.minShadowSize = 0.08f;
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

}  // namespace cf::render::street
