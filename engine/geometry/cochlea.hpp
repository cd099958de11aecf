#pragma once
/// @file cochlea.hpp
/// @brief The cochlea a scene asks for: the built-in parametric model, or wall and membrane
/// meshes loaded from files and placed by the scene's scale and rigid transform.

#include "engine/geometry/parametric_cochlea.hpp"
#include "engine/scene/scene.hpp"

namespace cisim {

/// Generates or loads the cochlea of `spec`. Throws CochleaError (parameters) or MeshError
/// (files). A loaded cochlea has no rings and no dimensions; its entry point, entry tangent and
/// modiolar axis come from the scene, moved with the mesh.
CochleaModel build_cochlea(const CochleaSpec& spec);

/// One line per mesh: name, vertices, triangles and bounding box, for logs.
std::string describe_mesh(const TriangleMesh& mesh);

}  // namespace cisim
