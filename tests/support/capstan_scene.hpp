#pragma once
/// @file capstan_scene.hpp
/// @brief The capstan scene of the contact tests and benchmarks: a rod (d = 0.1 mm, E = 100 MPa)
/// lying a quarter turn round a post (radius 5 mm, 720 facets), its clamp pulled back 1 mm in
/// 10 load steps while a dead load T0 along -x pulls its tip onward; and the same rod in the
/// V-shaped channel of a waisted post, its two faces pressed at every point (the ridge capstan).

#include "engine/beam/beam_model.hpp"
#include "engine/geometry/surface_index.hpp"
#include "engine/scene/scene.hpp"
#include "tests/support/test_meshes.hpp"

#include <numbers>

namespace cisim::test {

/// Everything one capstan solve needs.
struct CapstanScene {
  SurfaceIndex wall;
  BeamModel model;
  LoadSpec load;
  ContactSpec contact;
  double tip_load_N = 0.0;
};

/// The scene with `elements` beam elements; T0 stretches the rod by `stretch`, so the bending
/// stiffness relative to the tension, EI / (R^2 T0), falls as 1 / stretch (0.4 % at 0.6 %).
/// A channel slope above 0 winds the rod in the waist of a post whose faces leave the radial
/// direction by that angle: each face takes N / (2 cos slope) of the radial load N, so the
/// friction acts as mu / cos(slope) (the V-belt's law).
inline CapstanScene capstan_scene(double stretch, double mu, int elements = 80, double channel_slope_rad = 0.0) {
  const double post_radius = 5.0, d = 0.1, youngs_MPa = 100.0;
  // The centreline's radius: on the post, or touching both faces of the channel.
  const double rho = post_radius + 0.5 * d / std::cos(channel_slope_rad);
  ImplantSpec implant;
  implant.elements = elements;
  implant.sections.push_back(
      {rho * 0.5 * std::numbers::pi, d, d, youngs_MPa, 0.3, 1100.0, Eigen::Vector3d(0, 0, 1.0 / rho)});
  BaseSpec base;
  base.position_mm = {rho, 0, 0};
  base.axis = {0, 1, 0};
  base.normal = {-1, 0, 0};
  CapstanScene scene{SurfaceIndex(channel_slope_rad > 0.0 ? waisted_post_mesh(post_radius, 2, channel_slope_rad, 720)
                                                          : cylinder_mesh(post_radius, -2, 2, 720, 4, false, 2)),
                     build_beam_model(implant, base), LoadSpec{}, ContactSpec{},
                     stretch * youngs_MPa * std::numbers::pi * d * d / 4.0};
  scene.load.tip_force_N = {-scene.tip_load_N, 0, 0};
  scene.load.base_displacement_mm = {0, -1.0, 0};
  scene.load.steps = 10;
  scene.contact.friction = mu;
  return scene;
}

}  // namespace cisim::test
