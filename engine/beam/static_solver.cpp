#include "engine/beam/static_solver.hpp"

#include "kernels/beam_element.hpp"
#include "kernels/block_tridiagonal.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>

namespace cisim {
namespace {

using kernels::Block6;
using kernels::Vector6;

/// Preallocated data of one solve: node arrays (structure of arrays), element results, the
/// tangent and its factor. Nothing in the Newton loop allocates.
struct Workspace {
  int element_count = 0;
  std::vector<double> x, y, z, qw, qx, qy, qz;  // current configuration, node-indexed
  std::vector<double> saved;                    // the same 7 arrays at the last accepted step
  std::vector<double> energy, force, tangent;   // kernel output, component-major
  kernels::BlockTridiagonal stiffness;          // free nodes 1..n, block row i-1 for node i
  kernels::BlockTridiagonalFactor factor;
  std::vector<double> residual;                 // 6 per free node
  std::vector<double> increment;

  explicit Workspace(const BeamState& state, int elements) : element_count(elements) {
    const int nodes = elements + 1;
    for (auto* v : arrays()) v->resize(nodes);
    for (int i = 0; i < nodes; ++i) {
      x[i] = state.position_mm[i].x();
      y[i] = state.position_mm[i].y();
      z[i] = state.position_mm[i].z();
      qw[i] = state.orientation[i].w();
      qx[i] = state.orientation[i].x();
      qy[i] = state.orientation[i].y();
      qz[i] = state.orientation[i].z();
    }
    saved.resize(7 * nodes);
    energy.resize(elements);
    force.resize(12 * elements);
    tangent.resize(144 * elements);
    stiffness.resize_and_zero(elements);
    factor.reserve(elements);
    residual.resize(6 * elements);
    increment.resize(6 * elements);
  }
  std::array<std::vector<double>*, 7> arrays() { return {&x, &y, &z, &qw, &qx, &qy, &qz}; }
  kernels::BeamNodesView nodes() const {
    return {x.data(), y.data(), z.data(), qw.data(), qx.data(), qy.data(), qz.data()};
  }
  /// Remembers the configuration (before a load step that may be cut).
  void save() {
    const std::size_t n = x.size();
    int k = 0;
    for (auto* v : arrays()) std::copy(v->begin(), v->end(), saved.begin() + n * k++);
  }
  /// Goes back to the remembered configuration.
  void restore() {
    const std::size_t n = x.size();
    int k = 0;
    for (auto* v : arrays()) {
      std::copy(saved.begin() + n * k, saved.begin() + n * (k + 1), v->begin());
      ++k;
    }
  }
  BeamState state() const {
    BeamState s;
    for (std::size_t i = 0; i < x.size(); ++i) {
      s.position_mm.emplace_back(x[i], y[i], z[i]);
      s.orientation.emplace_back(qw[i], qx[i], qy[i], qz[i]);
    }
    return s;
  }
  /// Entry (dof k of element e) of the element force array.
  double element_force(int e, int k) const { return force[k * element_count + e]; }
};

/// Runs the element kernel on the current configuration (with or without tangents).
void evaluate_elements(const BeamModel& model, Workspace& ws, bool with_tangent) {
  kernels::beam_elements_simd(ws.element_count, ws.nodes(), sections_view(model.elements),
                              {ws.energy.data(), ws.force.data(), with_tangent ? ws.tangent.data() : nullptr});
}

/// r = internal force - load_factor * tip load, on the free nodes.
void assemble_residual(Workspace& ws, const Vector6& tip_load, double load_factor) {
  const int n = ws.element_count;
  std::fill(ws.residual.begin(), ws.residual.end(), 0.0);
  for (int e = 0; e < n; ++e) {
    // Element e joins nodes e and e + 1, i.e. block rows e - 1 and e.
    for (int k = 0; k < 6; ++k) {
      if (e > 0) ws.residual[6 * (e - 1) + k] += ws.element_force(e, k);
      ws.residual[6 * e + k] += ws.element_force(e, 6 + k);
    }
  }
  for (int k = 0; k < 6; ++k) ws.residual[6 * (n - 1) + k] -= load_factor * tip_load[k];
}

/// Scatters the element tangents into the block-tridiagonal stiffness of the free nodes.
/// Loops run component by component over the elements, reading the kernel's output in order.
void assemble_tangent(Workspace& ws) {
  const int n = ws.element_count;
  auto& K = ws.stiffness;
  for (auto& b : K.diagonal) b.setZero();
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      const double* aa = ws.tangent.data() + (12 * i + j) * n;
      const double* ab = ws.tangent.data() + (12 * i + 6 + j) * n;
      const double* ba = ws.tangent.data() + (12 * (6 + i) + j) * n;
      const double* bb = ws.tangent.data() + (12 * (6 + i) + 6 + j) * n;
      // Element e joins nodes e and e + 1 = block rows e - 1 and e (node 0 is clamped).
      K.diagonal[0](i, j) += bb[0];
      for (int e = 1; e < n; ++e) {
        K.diagonal[e](i, j) += bb[e];
        K.diagonal[e - 1](i, j) += aa[e];
        K.upper[e - 1](i, j) = ab[e];
        K.lower[e - 1](i, j) = ba[e];
      }
    }
  }
}

/// Relative residual: forces in N and moments divided by the implant length, over a force scale.
double relative_residual(const Workspace& ws, double length_mm, double force_scale_N) {
  double sum = 0.0;
  for (std::size_t i = 0; i < ws.residual.size(); ++i) {
    const double r = (i % 6 < 3) ? ws.residual[i] : ws.residual[i] / length_mm;
    sum += r * r;
  }
  return std::sqrt(sum) / force_scale_N;
}

/// x += dx, q <- exp([dtheta]) q on the free nodes.
void apply_increment(Workspace& ws, const std::vector<double>& d, double scale) {
  for (int i = 1; i <= ws.element_count; ++i) {
    const double* di = d.data() + 6 * (i - 1);
    ws.x[i] += scale * di[0];
    ws.y[i] += scale * di[1];
    ws.z[i] += scale * di[2];
    const Eigen::Vector3d spin = scale * Eigen::Vector3d(di[3], di[4], di[5]);
    const double angle = spin.norm();
    Eigen::Quaterniond dq = Eigen::Quaterniond::Identity();
    if (angle > 0.0) dq = Eigen::Quaterniond(Eigen::AngleAxisd(angle, spin / angle));
    const Eigen::Quaterniond q = (dq * Eigen::Quaterniond(ws.qw[i], ws.qx[i], ws.qy[i], ws.qz[i])).normalized();
    ws.qw[i] = q.w();
    ws.qx[i] = q.x();
    ws.qy[i] = q.y();
    ws.qz[i] = q.z();
  }
}

/// Largest rotation increment of any node, rad.
double largest_rotation(const std::vector<double>& d) {
  double worst = 0.0;
  for (std::size_t i = 0; i < d.size(); i += 6)
    worst = std::max(worst, std::sqrt(d[i + 3] * d[i + 3] + d[i + 4] * d[i + 4] + d[i + 5] * d[i + 5]));
  return worst;
}

/// Size of an update: the largest node move over the implant length, or the largest turn in rad.
double scaled_increment(const std::vector<double>& d, double length_mm) {
  double worst = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) worst = std::max(worst, std::abs(i % 6 < 3 ? d[i] / length_mm : d[i]));
  return worst;
}

struct NewtonOutcome {
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;
  std::string reason;
};

/// Newton's method at one load factor, from the current configuration.
NewtonOutcome newton(const BeamModel& model, Workspace& ws, const Vector6& tip_load, double load_factor,
                     const SolverSpec& solver, double force_scale_N, std::vector<double>& history) {
  // A Newton step turning a node by more than this is scaled down: the exponential update stays
  // well inside the logarithm's range, and a wild first step cannot flip the beam.
  constexpr double max_rotation_step_rad = 1.0;
  NewtonOutcome out;
  double last_step = std::numeric_limits<double>::infinity();  // scaled size of the last update
  for (int it = 0;; ++it) {
    evaluate_elements(model, ws, false);                               // forces at the iterate
    assemble_residual(ws, tip_load, load_factor);                       // out-of-balance force
    out.residual = relative_residual(ws, model.length_mm, force_scale_N);
    out.iterations = it;
    history.push_back(out.residual);
    // Converged when the residual is below tolerance, or when Newton's last step moved nothing
    // beyond rounding: very slender beams have a rounding floor of the residual (axial stiffness
    // times the rounding of the stretch) above a strict tolerance.
    const bool at_rounding_floor =
        last_step < solver.increment_tolerance && out.residual <= std::sqrt(solver.residual_tolerance);
    if (out.residual <= solver.residual_tolerance || at_rounding_floor) {
      out.converged = true;
      return out;
    }
    if (!std::isfinite(out.residual) || out.residual > 1e12) {
      out.reason = fmt::format("residual {} after {} iterations", out.residual, it);
      return out;
    }
    if (it == solver.max_iterations) {
      out.reason = fmt::format("no convergence in {} iterations (residual {:.3e})", it, out.residual);
      return out;
    }
    evaluate_elements(model, ws, true);                                 // exact tangent
    assemble_tangent(ws);                                               // block tridiagonal
    if (!kernels::factorize(ws.stiffness, ws.factor)) {                 // O(n) block LU
      out.reason = fmt::format("singular tangent at iteration {}", it);
      return out;
    }
    for (std::size_t i = 0; i < ws.residual.size(); ++i) ws.increment[i] = -ws.residual[i];
    kernels::solve_in_place(ws.factor, ws.increment.data());            // Newton direction
    const double turn = largest_rotation(ws.increment);
    const double scale = turn > max_rotation_step_rad ? max_rotation_step_rad / turn : 1.0;
    apply_increment(ws, ws.increment, scale);
    last_step = scale * scaled_increment(ws.increment, model.length_mm);
  }
}

}  // namespace

StaticResult solve_static(const BeamModel& model, const LoadSpec& load, const SolverSpec& solver) {
  const auto start = std::chrono::steady_clock::now();
  const int n = model.elements.count();
  Workspace ws(model.rest_state, n);
  Vector6 tip_load;
  tip_load << load.tip_force_N, load.tip_moment_N_mm;

  // The residual is measured against the full load, or, with no load, against the force that
  // bends the stiffest element by a radian over the implant's length.
  double force_scale = load.tip_force_N.norm() + load.tip_moment_N_mm.norm() / model.length_mm;
  if (force_scale == 0.0) {
    double ei = 0.0;
    for (double v : model.elements.bending_stiffness_N_mm2) ei = std::max(ei, v);
    force_scale = ei / (model.length_mm * model.length_mm);
  }

  StaticResult result;
  result.residual_history.reserve(static_cast<std::size_t>(load.steps) * 8);
  const double nominal_increment = 1.0 / load.steps;
  double increment = nominal_increment;
  double load_factor = 0.0;
  int cuts = 0;
  while (load_factor < 1.0) {
    double target = load_factor + increment;
    if (target > 1.0 - 1e-12) target = 1.0;  // no sliver of a step from rounding of 1/steps
    ws.save();
    const std::size_t history_start = result.residual_history.size();
    const NewtonOutcome o = newton(model, ws, tip_load, target, solver, force_scale, result.residual_history);
    if (!o.converged) {
      // Cut: go back to the last equilibrium and try half the increment.
      ws.restore();
      result.residual_history_step.resize(result.residual_history.size(), -1);
      if (++cuts > solver.max_step_cuts) {
        result.failure_reason = fmt::format(
            "Newton failed at load factor {:.6g} after {} step cuts (last increment {:.3g}): {}", target,
            cuts - 1, increment, o.reason);
        break;
      }
      increment *= 0.5;
      continue;
    }
    load_factor = target;
    const int step_index = static_cast<int>(result.steps.size());
    result.residual_history_step.resize(history_start, -1);
    result.residual_history_step.resize(result.residual_history.size(), step_index);
    const int last = n;
    result.steps.push_back({load_factor, Eigen::Vector3d(ws.x[last], ws.y[last], ws.z[last]), o.iterations,
                            o.residual, cuts});
    cuts = 0;
    increment = std::min(nominal_increment, 2.0 * increment);  // grow back after a cut
  }
  result.converged = result.failure_reason.empty();
  result.final_state = ws.state();
  // Reaction of the clamp on the beam: the internal force at the base node.
  evaluate_elements(model, ws, false);
  for (int k = 0; k < 3; ++k) {
    result.base_reaction_force_N[k] = ws.element_force(0, k);
    result.base_reaction_moment_N_mm[k] = ws.element_force(0, 3 + k);
  }
  result.solve_time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace cisim
