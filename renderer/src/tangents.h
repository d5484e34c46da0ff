// Per-vertex tangents for normal mapping, used by every mesh that computes its own: the built-in
// street's MeshBuilder (street_mesh.cpp) and glTF primitives that have a normal map but no
// TANGENT (gltf_meshes.cpp).
//
// The convention is glTF 2.0's (docs/GLTF.md "Tangent space"): Mesh::tangents[i].xyz is the unit
// tangent along +u, orthogonal to the normal, and the bitangent is
//
//     B = cross(N, T.xyz) * T.w,   T.w = ±1,
//
// pointing "up" in the image, i.e. towards *decreasing* v (glTF's v runs down the image from its
// top row). That is the +Y (green) axis of a glTF normal map. So for a mapping that is not
// mirrored, dP/dv points opposite to cross(N, T) and w = +1; a mirrored mapping gets w = −1.
// (MikkTSpace fed glTF's raw UVs reports the opposite sign, because it aligns B with +v.)
#pragma once

#include "renderer/scene.h"

namespace cf::render {

// Fills mesh.tangents (one per position) from the UV gradients of the triangles (Lengyel's
// method: per-triangle dP/du and dP/dv summed at each vertex), the tangent Gram-Schmidt
// orthogonalised against the vertex normal. Needs mesh.normals (unit, one per position) and
// mesh.indices; without mesh.uvs, or where the UVs are degenerate, the tangent is an arbitrary
// unit vector perpendicular to the normal and w = +1.
void computeTangents(Mesh& mesh);

}  // namespace cf::render
