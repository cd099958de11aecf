#pragma once
/// @file bench_chain.hpp
/// @brief A bent beam configuration for benchmarks: the kernels' inputs in SoA form.

#include "engine/beam/beam_model.hpp"

#include <cmath>
#include <vector>

namespace cisim::bench {

/// A straight 25 mm tapered implant of n elements, with its nodes moved onto a helix-like bend
/// so that every element has a non-trivial relative rotation.
struct BentChain {
  BeamModel model;
  std::vector<double> x, y, z, qw, qx, qy, qz;
  std::vector<double> energy, force, tangent;

  explicit BentChain(int n) {
    ImplantSpec implant;
    implant.elements = n;
    implant.sections.push_back({25.0, 0.8, 0.5, 250.0, 0.45, 1100.0, Eigen::Vector3d(0.01, 0.08, 0.03)});
    model = build_beam_model(implant, BaseSpec{});
    const auto& s = model.rest_state;
    for (int i = 0; i <= n; ++i) {
      // Perturb the rest shape a little so that the beam is strained.
      const Eigen::Quaterniond q = s.orientation[i] * Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * std::sin(i), Eigen::Vector3d::UnitY()));
      x.push_back(s.position_mm[i].x() * 1.001);
      y.push_back(s.position_mm[i].y() + 0.01 * std::cos(i));
      z.push_back(s.position_mm[i].z());
      qw.push_back(q.w());
      qx.push_back(q.x());
      qy.push_back(q.y());
      qz.push_back(q.z());
    }
    energy.resize(n);
    force.resize(12 * n);
    tangent.resize(144 * n);
  }
  kernels::BeamNodesView nodes() const { return {x.data(), y.data(), z.data(), qw.data(), qx.data(), qy.data(), qz.data()}; }
  kernels::BeamElementOutput out(bool with_tangent) { return {energy.data(), force.data(), with_tangent ? tangent.data() : nullptr}; }
};

}  // namespace cisim::bench
