/// @file cochlea.cpp
/// @brief Builds the scene's cochlea from its parameters or its mesh files.

#include "engine/geometry/cochlea.hpp"

#include "engine/geometry/mesh_io.hpp"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <numbers>

namespace cisim {
namespace {

/// The scene's placement of its mesh files.
MeshPlacement placement_of(const CochleaSpec& spec) {
  MeshPlacement p;
  p.scale = spec.mesh_scale;
  p.rotation = Eigen::AngleAxisd(spec.mesh_rotation_deg * std::numbers::pi / 180.0,
                                 spec.mesh_rotation_axis.normalized())
                   .toRotationMatrix();
  p.translation_mm = spec.mesh_translation_mm;
  p.flip_winding = spec.flip_winding;
  return p;
}

/// Loads one mesh file and logs what loading dropped or merged.
TriangleMesh load_logged(const std::string& path, const MeshPlacement& placement) {
  MeshLoadReport report;
  TriangleMesh mesh = load_mesh(path, placement, &report);
  spdlog::info("loaded {}", describe_mesh(mesh));
  return mesh;
}

}  // namespace

CochleaModel build_cochlea(const CochleaSpec& spec) {
  if (spec.source != "mesh") return generate_cochlea(spec);
  const MeshPlacement placement = placement_of(spec);
  CochleaModel model;
  model.wall = load_logged(spec.wall_mesh, placement);
  model.wall.name = "wall";
  if (!spec.membrane_mesh.empty()) {
    model.membrane = load_logged(spec.membrane_mesh, placement);
    model.membrane.name = "membrane";
  }
  model.entry_point_mm = placement.rotation * (placement.scale * spec.entry_point_mm) + placement.translation_mm;
  model.entry_tangent = (placement.rotation * spec.entry_tangent).normalized();
  model.modiolar_axis = (placement.rotation * spec.modiolar_axis).normalized();
  model.modiolus_origin_mm = placement.rotation * (placement.scale * spec.modiolus_point_mm) + placement.translation_mm;
  return model;
}

std::string describe_mesh(const TriangleMesh& mesh) {
  if (mesh.vertices_mm.empty()) return fmt::format("{}: empty", mesh.name);
  Eigen::Vector3d lo = mesh.vertices_mm.front(), hi = lo;
  for (const auto& v : mesh.vertices_mm) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return fmt::format("{}: {} vertices, {} triangles, box [{:.3f}, {:.3f}] x [{:.3f}, {:.3f}] x [{:.3f}, {:.3f}] mm",
                     mesh.name, mesh.vertex_count(), mesh.triangle_count(), lo.x(), hi.x(), lo.y(), hi.y(),
                     lo.z(), hi.z());
}

}  // namespace cisim
