// builtin:street's props (street_generator.h): the shared meshes (crate, barrel, fire, sandbag
// wall, lamp post, APC) modelled once at the origin and placed as instances, and the dynamic
// objects (drones, the patrolling APC, a swinging sign, a fan) with their motion. Relies on the
// ground height (the craters), the burning rubble and the alley's barrel recorded by the
// buildings; records the fires, lamps, parked vehicles and muzzle flashes for the lights.
#include <algorithm>
#include <cmath>

#include "street_generator.h"

namespace cf::render::street {
namespace {

glm::mat4 scaling(float s) { return glm::mat4(glm::vec4(s, 0, 0, 0), glm::vec4(0, s, 0, 0), glm::vec4(0, 0, s, 0), glm::vec4(0, 0, 0, 1)); }

}  // namespace

void StreetGenerator::props() {
    Rng rng = stream(4);
    // Shared meshes, modelled at the origin standing on y = 0.
    MeshBuilder crate("crate", m_mat.wood);
    crate.box({-0.48f, 0.0f, -0.48f}, {0.48f, 0.96f, 0.48f}, 1.0f, cell(0.5f));
    for (int i = 0; i < 4; ++i) {  // corner posts and the top and bottom boards
        const float sx = (i & 1) ? 1.0f : -1.0f, sz = (i & 2) ? 1.0f : -1.0f;
        crate.box({sx * 0.5f - 0.05f, 0.0f, sz * 0.5f - 0.05f}, {sx * 0.5f + 0.05f, 1.0f, sz * 0.5f + 0.05f}, 1.0f, 10.0f);
        for (float y : {0.0f, 0.9f}) {
            if (i < 2) crate.box({-0.5f, y, sx * 0.5f - 0.04f}, {0.5f, y + 0.1f, sx * 0.5f + 0.04f}, 1.0f, 10.0f);
            else crate.box({sx * 0.5f - 0.04f, y, -0.5f}, {sx * 0.5f + 0.04f, y + 0.1f, 0.5f}, 1.0f, 10.0f);
        }
    }
    const int crateMesh = addMesh(crate.finish());

    MeshBuilder barrel("barrel", m_mat.rust);
    barrel.cylinder({0, 0, 0}, 0.3f, 0.9f, segments(20), segments(6), 1.0f, true);
    for (float y : {0.22f, 0.64f}) barrel.cylinder({0, y, 0}, 0.315f, 0.04f, segments(20), 1, 1.0f, false);
    const int barrelMesh = addMesh(barrel.finish());

    MeshBuilder fire("fire_glow", m_mat.fireGlow);
    fire.ellipsoid({0, 0.05f, 0}, {0.24f, 0.12f, 0.24f}, segments(12), segments(6), 1.0f);
    const int fireMesh = addMesh(fire.finish());

    MeshBuilder sandbags("sandbag_wall", m_mat.cloth);
    for (int row = 0; row < 3; ++row)
        for (int i = 0; i < 9; ++i) {
            // Bags laid on a gentle arc, each course offset by half a bag.
            const float angle = (static_cast<float>(i) - 4.0f + (row & 1 ? 0.5f : 0.0f)) * 0.075f;
            sandbags.setTransform(rotationY(angle) * translation({0, 0.11f + 0.2f * static_cast<float>(row), -8.0f}));
            sandbags.ellipsoid({0, 0, 8.0f}, {0.31f, 0.11f, 0.18f}, segments(10), segments(6), 0.6f);
        }
    const int sandbagMesh = addMesh(sandbags.finish());

    MeshBuilder post("lamp_post", m_mat.rust);
    post.cylinder({0, 0, 0}, 0.16f, 0.6f, segments(12), 1, 1.0f, true);
    post.cylinder({0, 0.6f, 0}, 0.08f, 5.0f, segments(12), segments(5), 1.0f, true);
    post.box({-0.05f, 5.45f, -0.05f}, {1.3f, 5.55f, 0.05f}, 1.0f, cell(0.5f));
    post.box({1.0f, 5.3f, -0.18f}, {1.6f, 5.45f, 0.18f}, 1.0f, 10.0f);
    const int postMesh = addMesh(post.finish());
    MeshBuilder glow("lamp_glow", m_mat.lampGlow);
    glow.box({1.05f, 5.26f, -0.14f}, {1.55f, 5.3f, 0.14f}, 1.0f, 10.0f);
    const int glowMesh = addMesh(glow.finish());

    MeshBuilder apc("apc", m_mat.paint);
    apc.box({-1.2f, 0.5f, -2.6f}, {1.2f, 1.7f, 2.6f}, 2.0f, cell(0.5f));
    apc.box({-1.0f, 1.7f, -2.2f}, {1.0f, 2.0f, 1.6f}, 2.0f, cell(0.5f));
    apc.box({-0.7f, 2.0f, -1.0f}, {0.7f, 2.45f, 0.8f}, 2.0f, cell(0.5f));
    apc.setTransform(translation({0, 2.2f, 0.8f}) * rotationX(kPi * 0.5f));
    apc.cylinder({0, 0, 0}, 0.07f, 2.0f, segments(10), 2, 1.0f, true);
    for (int i = 0; i < 6; ++i) {
        const float x = (i & 1) ? 1.55f : -1.2f, zw = -1.7f + 1.7f * static_cast<float>(i / 2);
        apc.setTransform(translation({x, 0.5f, zw}) * rotationZ(kPi * 0.5f));
        apc.cylinder({0, 0, 0}, 0.5f, 0.35f, segments(16), 1, 1.0f, true);
    }
    const int apcMesh = m_apcMesh = addMesh(apc.finish());

    const auto place = [&](const char* name, int mesh, float x, float z, float yaw, float scale = 1.0f) -> Object& {
        Object& o = addObject(name, mesh, translation({x, groundY(x, z), z}) * rotationY(yaw) * scaling(scale));
        o.minScreenSize = o.minShadowMapSize = 0.004f;  // props drop out of shadow maps early
        return o;
    };
    // Crates stacked against the facades, in twos and threes.
    for (int stack = 0; stack < 12; ++stack) {
        const float side = (stack & 1) ? 1.0f : -1.0f;
        const float z = kStreetNear - 10.0f - 11.5f * static_cast<float>(stack) + rng.range(-2.0f, 2.0f);
        const float x = side * rng.range(kFacade - 1.6f, kFacade - 0.7f);
        const int n = rng.between(1, 3);
        for (int i = 0; i < n; ++i) {
            const float s = rng.range(0.75f, 1.0f);
            Object& o = place("crate", crateMesh, x + rng.range(-0.1f, 0.1f), z + static_cast<float>(i) * 1.05f, rng.range(-0.2f, 0.2f), s);
            if (i == 2) o.world = translation({0, s * 0.98f, -1.05f}) * o.world;  // stacked on the one before
        }
    }
    for (int i = 0; i < 4; ++i) place("crate", crateMesh, kFacade + rng.range(2.0f, 8.0f), kAlleyFar + rng.range(0.6f, 1.4f), rng.range(0.0f, 1.0f));
    const auto flames = [&](float x, float z, float y, float scale) {
        Object& o = addObject("fire", fireMesh, translation({x, y, z}) * scaling(scale));
        o.castsShadows = false;
    };
    // Barrels in small groups, some burning.
    for (int group = 0; group < 9; ++group) {
        const float side = (group & 1) ? -1.0f : 1.0f;
        const float z = kStreetNear - 16.0f - 15.0f * static_cast<float>(group) + rng.range(-3.0f, 3.0f);
        const float x = side * rng.range(kFacade - 2.5f, kFacade - 0.6f);
        const int n = rng.between(1, 4);
        for (int i = 0; i < n; ++i) {
            const float bx = x + rng.range(-0.7f, 0.7f), bz = z + rng.range(-0.7f, 0.7f);
            place("barrel", barrelMesh, bx, bz, rng.range(0.0f, 2.0f * kPi));
            if (i == 0 && group % 2 == 0) {
                flames(bx, bz, groundY(bx, bz) + 0.9f, 1.0f);
                m_fires.emplace_back(bx, groundY(bx, bz) + 1.4f, bz);
            }
        }
    }
    place("barrel", barrelMesh, m_alleyBarrel.x, m_alleyBarrel.z, 0.3f);
    flames(m_alleyBarrel.x, m_alleyBarrel.z, m_alleyBarrel.y + 0.9f, 1.0f);
    m_fires.push_back(m_alleyBarrel + glm::vec3(0, 1.4f, 0));
    for (const glm::vec3& f : m_burningRubble) {
        flames(f.x, f.z, f.y, 3.0f);
        m_fires.push_back(f + glm::vec3(0, 0.8f, 0));
    }
    // Sandbag barricades across parts of the road; two hold a firing soldier's muzzle flash.
    const glm::vec4 barricades[] = {{-2.5f, 0, -18.0f, 0.15f}, {3.0f, 0, -47.0f, -0.25f}, {-1.5f, 0, -84.0f, 0.1f},
                                    {2.5f, 0, -110.0f, 0.0f}, {-4.5f, 0, -64.0f, kPi * 0.5f}};
    for (const glm::vec4& b : barricades) place("sandbags", sandbagMesh, b.x, b.z, b.w);
    m_muzzles.emplace_back(glm::vec3(-2.3f, 1.35f, -18.6f), glm::normalize(glm::vec3(0.05f, -0.05f, -1.0f)));
    m_muzzles.emplace_back(glm::vec3(2.7f, 1.35f, -47.6f), glm::normalize(glm::vec3(-0.15f, -0.04f, -1.0f)));
    // Lamp posts every 12 m, staggered, the arm over the road.
    for (int side = -1; side <= 1; side += 2) {
        for (float z = kStreetNear - (side < 0 ? 6.0f : 12.0f); z > kStreetFar + 4.0f; z -= 12.0f) {
            if (side > 0 && z < kAlleyNear + 1.0f && z > kAlleyFar - 1.0f) continue;
            const float x = static_cast<float>(side) * (kFacade - 0.6f);
            const float yaw = side < 0 ? 0.0f : kPi;
            place("lamp_post", postMesh, x, z, yaw);
            Object& lampGlow = place("lamp_glow", glowMesh, x, z, yaw);
            lampGlow.castsShadows = false;
            m_lamps.push_back(lampGlow.world);
        }
    }
    // Vehicles: a parked APC with its lights on and a burnt-out wreck, both static.
    const glm::mat4 parked = translation({4.0f, groundY(4.0f, -96.0f), -96.0f}) * rotationY(kPi + 0.12f);
    addObject("apc_parked", apcMesh, parked);
    m_parkedVehicles.push_back(parked);
    addObject("apc_wreck", apcMesh, translation({-4.2f, groundY(-4.2f, -58.0f) - 0.25f, -58.0f}) * rotationY(0.7f) * rotationZ(0.08f));
    m_fires.emplace_back(-4.2f, 2.6f, -58.0f);
}

void StreetGenerator::dynamics() {
    MeshBuilder drone("drone", m_mat.paint);
    drone.ellipsoid({0, 0, 0}, {0.45f, 0.22f, 0.6f}, segments(16), segments(10), 1.0f);
    for (int i = 0; i < 4; ++i) {
        const float sx = (i & 1) ? 1.0f : -1.0f, sz = (i & 2) ? 1.0f : -1.0f;
        drone.box({std::min(0.0f, sx * 0.75f), -0.03f, sz * 0.5f - 0.03f}, {std::max(0.0f, sx * 0.75f), 0.03f, sz * 0.5f + 0.03f}, 1.0f, 10.0f);
        drone.cylinder({sx * 0.75f, 0.03f, sz * 0.5f}, 0.28f, 0.03f, segments(14), 1, 1.0f, true);
    }
    const int droneMesh = addMesh(drone.finish());
    const auto dynamic = [&](const char* name, int mesh, const glm::mat4& world, const Motion& motion) {
        Object& o = addObject(name, mesh, world);
        o.dynamic = true;
        o.motion = motion;
        o.minScreenSize = o.minShadowMapSize = 0.001f;
    };
    dynamic("drone_hover", droneMesh, translation({1.5f, 6.5f, -30.0f}),
            {.amplitude = {0.0f, 0.4f, 0.0f}, .frequency = 0.25f, .phase = 0.0f, .spinAxis = {0, 1, 0}, .spin = 0.6f});
    dynamic("drone_patrol", droneMesh, translation({-2.0f, 9.0f, -70.0f}),
            {.amplitude = {4.0f, 0.3f, 6.0f}, .frequency = 0.05f, .phase = 1.0f, .spinAxis = {0, 1, 0}, .spin = -0.2f});

    // The patrolling APC shares the parked one's mesh.
    dynamic("apc_patrol", m_apcMesh, translation({-2.8f, roadHeight(-2.8f, -120.0f), -120.0f}),
            {.amplitude = {0.0f, 0.0f, 14.0f}, .frequency = 0.02f, .phase = 0.0f, .spinAxis = {0, 1, 0}, .spin = 0.0f});

    // A shop sign swaying on its bracket over the right pavement.
    MeshBuilder sign("sign", m_mat.rust);
    sign.box({-0.6f, -0.75f, -0.03f}, {0.6f, 0.0f, 0.03f}, 1.2f, cell(0.3f));
    const int signMesh = addMesh(sign.finish());
    const glm::vec3 signAt(kFacade - 0.9f, 4.3f, -27.0f);
    chunk(m_mat.rust, 1, signAt.z, glm::mat4(1.0f)).box({signAt.x - 0.6f, 4.3f, signAt.z - 0.03f}, {kFacade, 4.38f, signAt.z + 0.03f}, 1.0f, 10.0f);
    dynamic("sign_swing", signMesh, translation(signAt) * rotationY(kPi * 0.5f),
            {.amplitude = {0.0f, 0.0f, 0.08f}, .frequency = 0.7f, .phase = 0.5f, .spinAxis = {0, 1, 0}, .spin = 0.0f});

    // A ventilation fan turning in a left-hand wall, its housing static.
    MeshBuilder fan("fan", m_mat.rust);
    fan.setTransform(rotationX(kPi * 0.5f));
    fan.cylinder({0, -0.04f, 0}, 0.08f, 0.08f, segments(12), 1, 1.0f, true);
    for (int i = 0; i < 4; ++i) {
        fan.setTransform(rotationZ(kPi * 0.5f * static_cast<float>(i) + 0.3f) * rotationX(0.3f));
        fan.box({0.06f, -0.09f, -0.01f}, {0.48f, 0.09f, 0.01f}, 1.0f, 10.0f);
    }
    const int fanMesh = addMesh(fan.finish());
    const glm::mat4 fanWorld = translation({-kFacade + 0.15f, 2.9f, -40.0f}) * rotationY(kPi * 0.5f);
    MeshBuilder& housing = chunk(m_mat.rust, -1, -40.0f, fanWorld);
    housing.box({-0.6f, -0.6f, -0.15f}, {0.6f, -0.52f, 0.05f}, 1.0f, 10.0f);
    housing.box({-0.6f, 0.52f, -0.15f}, {0.6f, 0.6f, 0.05f}, 1.0f, 10.0f);
    housing.box({-0.6f, -0.52f, -0.15f}, {-0.52f, 0.52f, 0.05f}, 1.0f, 10.0f);
    housing.box({0.52f, -0.52f, -0.15f}, {0.6f, 0.52f, 0.05f}, 1.0f, 10.0f);
    dynamic("fan_spin", fanMesh, fanWorld,
            {.amplitude = {0.0f, 0.0f, 0.0f}, .frequency = 0.0f, .phase = 0.0f, .spinAxis = {0, 0, 1}, .spin = 5.0f});
}

}  // namespace cf::render::street
