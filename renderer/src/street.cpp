// builtin:street — the generated level (docs/STREET.md).
//
// Layout, in metres: the street runs along −Z from z = +12 to z = −138. The road is |x| < 6 with a
// camber and shell craters, pavements reach the facades at |x| = 9.5, buildings are 12 m deep on
// both sides (an alley cuts the right side at z ∈ [−62, −56]) and a building closes the far end.
// Static geometry is modelled in world space and grouped into meshes by material and by a 24 m
// stretch of street per side, so per-mesh culling works; repeated props (crates, barrels,
// sandbag walls, lamp posts, vehicles) are instances of shared meshes.
//
// This file: the materials, the sun and sky, the craters, the road and pavements, and the
// cameras; the buildings, props and lights are in street_buildings.cpp, street_props.cpp and
// street_lights.cpp (street_generator.h says what each part relies on).
#include "renderer/street.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "street_generator.h"
#include "street_textures.h"

namespace cf::render {
namespace street {

void StreetGenerator::materials() {
    const street::StreetTextures t = street::addStreetTextures(m_scene.textures, m_seed, m_textureSize);
    const auto make = [&](const char* name, int albedo, int normal, float power, float intensity) {
        Material m;
        m.name = name;
        m.albedoTexture = albedo;
        m.normalTexture = normal;
        m.specPower = power;
        m.specIntensity = intensity;
        return m;
    };
    m_mat.asphalt = addMaterial(make("asphalt", t.asphalt, t.asphaltNormal, 16, 0.15f));
    m_mat.pavement = addMaterial(make("pavement", t.pavement, t.pavementNormal, 24, 0.2f));
    m_mat.concrete = addMaterial(make("concrete", t.concrete, -1, 16, 0.15f));
    m_mat.brick = addMaterial(make("brick", t.brick, t.brickNormal, 12, 0.1f));
    m_mat.plaster = addMaterial(make("plaster", t.plaster, t.plasterNormal, 10, 0.1f));
    m_mat.rust = addMaterial(make("rusted_metal", t.rust, -1, 40, 0.35f));
    m_mat.paint = addMaterial(make("painted_metal", t.paint, -1, 64, 0.5f));
    m_mat.wood = addMaterial(make("wood", t.wood, -1, 12, 0.12f));
    m_mat.cloth = addMaterial(make("sandbag", t.cloth, t.clothNormal, 6, 0.05f));
    m_mat.glass = addMaterial(make("window_glass", t.glass, -1, 256, 0.9f));
    Material lit = make("window_lit", t.windowLit, -1, 64, 0.4f);
    lit.emissive = {1.2f, 0.8f, 0.4f};
    m_mat.windowLit = addMaterial(lit);
    Material interior = make("interior", -1, -1, 4, 0.0f);
    interior.albedo = glm::vec3(0.06f);
    m_mat.interior = addMaterial(interior);
    Material glow = make("lamp_glow", -1, -1, 8, 0.0f);
    glow.emissive = {6.0f, 4.2f, 2.0f};
    m_mat.lampGlow = addMaterial(glow);
    Material fire = make("fire_glow", -1, -1, 4, 0.0f);
    fire.albedo = {1.0f, 0.6f, 0.3f};
    fire.emissive = {8.0f, 3.0f, 0.8f};
    m_mat.fireGlow = addMaterial(fire);
    Material fence = make("chain_link", t.fence, -1, 48, 0.4f);
    fence.alphaMask = true;
    fence.doubleSided = true;
    m_mat.fence = addMaterial(fence);
    Material banner = make("banner", t.banner, -1, 8, 0.05f);
    banner.alphaMask = true;
    banner.doubleSided = true;
    m_mat.banner = addMaterial(banner);
    Material rubble = make("rubble", t.concrete, t.plasterNormal, 12, 0.1f);
    rubble.albedo = {0.85f, 0.8f, 0.74f};
    m_mat.rubble = addMaterial(rubble);
    // The shop windows' panes: thin, slightly green glass, drawn in the forward pass over the dark
    // shop behind it; its highlights come from its uber-lights. Glass hardly scatters light: its
    // diffuse albedo is low (it tints what it covers a little), its specular carries it.
    Material shop = make("shop_glass", -1, -1, 128, 0.5f);
    shop.albedo = {0.10f, 0.14f, 0.12f};
    shop.alpha = 0.3f;
    shop.blend = true;
    shop.doubleSided = true;
    m_mat.shopGlass = addMaterial(shop);
}

void StreetGenerator::environment() {
    // A low evening sun (37° up) ahead of the street camera, a little to the left: the road and
    // the right pavement are sunlit, the left facades throw their roofline's shadow diagonally
    // onto the road, the right facades catch the light at a grazing angle.
    m_scene.sun.direction = glm::normalize(glm::vec3(-0.25f, 0.60f, -0.76f));
    m_scene.sun.color = {1.0f, 0.62f, 0.36f};
    m_scene.sun.intensity = 2.2f;
    // The optional lightning (cellframe render --lightning): a double strike, then a long one.
    m_scene.sun.flashes = {{0.20, 0.25, 6.0f}, {0.50, 0.15, 4.0f}, {2.30, 0.40, 8.0f}};
    m_scene.skyColor = {0.40f, 0.34f, 0.29f};  // Helghan haze
    m_scene.groundColor = {0.11f, 0.09f, 0.07f};
    m_scene.ambient = glm::vec3(0.02f, 0.018f, 0.016f);
}

void StreetGenerator::craters() {
    Rng rng = stream(1);
    for (int i = 0; i < 7; ++i) {
        const float z = kStreetNear - 14.0f - static_cast<float>(i) * 19.0f + rng.range(-5.0f, 5.0f);
        m_craters.push_back({{rng.range(-3.5f, 3.5f), z}, rng.range(1.2f, 2.3f), rng.range(0.25f, 0.55f)});
    }
}

float StreetGenerator::roadHeight(float x, float z) const {
    const float across = x / kRoadHalf;
    float h = 0.06f * (1.0f - across * across);  // camber, 0 at the kerb
    for (const Crater& c : m_craters) {
        const float dx = x - c.centre.x, dz = z - c.centre.y;
        const float t2 = (dx * dx + dz * dz) / (c.radius * c.radius);
        if (t2 >= 2.25f) continue;
        if (t2 < 1.0f) h -= c.depth * (1.0f - t2) * (1.0f - t2);
        const float rim = (std::sqrt(t2) - 1.1f) / 0.4f;  // a raised lip of thrown-up asphalt
        if (rim * rim < 1.0f) h += 0.3f * c.depth * (1.0f - rim * rim);
    }
    return h;
}

void StreetGenerator::ground() {
    const float roadCell = cell(0.4f), paveCell = cell(0.6f);
    const auto road = [this](float x, float z) { return roadHeight(x, z); };
    const auto flat = [](float, float) { return kKerb; };
    for (float zHi = kStreetNear; zHi > kStreetFar + 1e-3f; zHi -= kChunk) {
        const float zLo = std::max(zHi - kChunk, kStreetFar), len = zHi - zLo, mid = (zHi + zLo) * 0.5f;
        chunk(m_mat.asphalt, 0, mid, glm::mat4(1.0f))
            .heightGrid(-kRoadHalf, zHi, kRoadHalf, zLo, cells(2 * kRoadHalf, roadCell), cells(len, roadCell), road, 4.0f);
        for (int side = -1; side <= 1; side += 2) {
            const float s = static_cast<float>(side);
            chunk(m_mat.pavement, side, mid, glm::mat4(1.0f))
                .heightGrid(s * kRoadHalf, zHi, s * kFacade, zLo, cells(kFacade - kRoadHalf, paveCell), cells(len, paveCell),
                            flat, 2.4f);
            chunk(m_mat.concrete, side, mid, glm::mat4(1.0f))
                .grid({s * kRoadHalf, kKerb, zHi}, {0, 0, zLo - zHi}, {0, -kKerb, 0}, {-s, 0, 0}, cells(len, paveCell), 1,
                      {0, 0}, {len / 2.0f, 0}, {0, kKerb / 2.0f});
        }
    }
}

void StreetGenerator::cameras() {
    const auto camera = [&](const char* name, const glm::vec3& eye, const glm::vec3& target) {
        Camera c;
        c.name = name;
        c.world = glm::inverse(glm::lookAt(eye, target, glm::vec3(0.0f, 1.0f, 0.0f)));
        c.yfov = 1.0471976f;  // 60°
        c.znear = 0.1f;
        c.zfar = 300.0f;
        m_scene.cameras.push_back(c);
    };
    camera("street", {1.0f, 1.7f, 8.0f}, {-0.5f, 2.4f, -40.0f});
    camera("overview", {0.0f, 30.0f, 28.0f}, {0.0f, 0.0f, -50.0f});
    camera("alley", {kAlleyEnd - 2.5f, 1.7f, kAlleyFar + 2.5f}, {-4.0f, 3.0f, -60.0f});
}

}  // namespace street

Scene buildStreet(const StreetOptions& options) { return street::StreetGenerator(options).build(); }

}  // namespace cf::render
