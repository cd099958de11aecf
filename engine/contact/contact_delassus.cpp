/// @file contact_delassus.cpp
/// @brief The contact rows of a Newton iterate: W = H K^-1 H^T (with the membrane's compliance),
/// and the contact forces on the nodes.
#include "engine/contact/contact_step.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>

namespace cisim::contact_step {

/// Weight of node `node` in the contact's centreline point, 0 if the contact does not touch it.
double node_weight(const Contact& c, int node) {
  if (node == c.element) return 1.0 - c.xi;
  if (node == c.element + 1) return c.xi;
  return 0.0;
}

/// The contact frame's rows: n only (frictionless) or (n, t1, t2).
Eigen::Matrix3d frame_rows(const Contact& c) {
  Eigen::Matrix3d f;
  f.row(0) = c.normal.transpose();
  f.row(1) = c.tangent1.transpose();
  f.row(2) = c.tangent2.transpose();
  return f;
}

/// The free nodes (block rows) the contacts touch, sorted, and the node -> selection map.
void select_rows(ContactWorkspace& cw) {
  for (int r : cw.rows) cw.node_to_selected[r + 1] = -1;
  cw.rows.clear();
  for (const Contact& c : cw.contacts) {
    for (int node : {c.element, c.element + 1}) {
      if (node == 0) continue;  // the clamp: prescribed, no compliance
      cw.rows.push_back(node - 1);
    }
  }
  std::sort(cw.rows.begin(), cw.rows.end());
  cw.rows.erase(std::unique(cw.rows.begin(), cw.rows.end()), cw.rows.end());
  for (int a = 0; a < static_cast<int>(cw.rows.size()); ++a) cw.node_to_selected[cw.rows[a] + 1] = a;
}

namespace {

/// Two contacts at the same collision point (element and xi): the planes of one point (up to four
/// in a crease) share their centreline compliances.
bool same_point(const Contact& x, const Contact& y) { return x.element == y.element && x.xi == y.xi; }

/// The centreline compliance H_i K^-1 H_j^T (3 x 3, mm/N) between two contacts' points, from the
/// selected translational blocks of K^-1.
Eigen::Matrix3d point_pair_compliance(const ContactWorkspace& cw, const Contact& ci, const Contact& cj) {
  const std::size_t k = cw.rows.size();
  Eigen::Matrix3d g = Eigen::Matrix3d::Zero();
  for (int p : {ci.element, ci.element + 1}) {
    const int a = p > 0 ? cw.node_to_selected[p] : -1;
    if (a < 0) continue;
    for (int q : {cj.element, cj.element + 1}) {
      const int b = q > 0 ? cw.node_to_selected[q] : -1;
      if (b < 0) continue;
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> block(
          cw.inverse_blocks.data() + 9 * (static_cast<std::size_t>(a) * k + b));
      g += node_weight(ci, p) * node_weight(cj, q) * block;
    }
  }
  return g;
}

/// Stores a K x K block w at contact block (i, j) of W (m K x m K, row-major), as scalars.
template <int K>
void store_block(const Eigen::Matrix3d& w, int i, int j, int m, double* delassus) {
  const std::size_t stride = static_cast<std::size_t>(m) * K;
  double* out = delassus + static_cast<std::size_t>(i) * K * stride + static_cast<std::size_t>(j) * K;
  for (int r = 0; r < K; ++r)
    for (int s = 0; s < K; ++s) out[r * stride + s] = w(r, s);
}

/// Adds a K x K block w at contact block (i, j) of W.
template <int K>
void add_block(const Eigen::Matrix3d& w, int i, int j, int m, double* delassus) {
  const std::size_t stride = static_cast<std::size_t>(m) * K;
  double* out = delassus + static_cast<std::size_t>(i) * K * stride + static_cast<std::size_t>(j) * K;
  for (int r = 0; r < K; ++r)
    for (int s = 0; s < K; ++s) out[r * stride + s] += w(r, s);
}

/// Contact j's block column of W: F_i G_ij F_j^T for every contact i, plus the membrane's
/// F_i Gm_ij F_j^T where both are on the membrane. Each entry gets the same operations whichever
/// columns a solve asks for, so that W read in parts has the bits of W made whole.
template <int K>
void fill_column(ContactWorkspace& cw, int j) {
  const int m = static_cast<int>(cw.contacts.size());
  const Contact& cj = cw.contacts[j];
  Eigen::Matrix3d g;
  for (int i = 0; i < m; ++i) {
    const Contact& ci = cw.contacts[i];
    if (i == 0 || !same_point(ci, cw.contacts[i - 1])) g = point_pair_compliance(cw, ci, cj);
    store_block<K>(cw.frames[i] * g * cw.frames[j].transpose(), i, j, m, cw.delassus.data());
  }
  if (!cw.membrane || cj.surface != ContactSurface::membrane) return;
  for (int i = 0; i < m; ++i) {
    const Contact& ci = cw.contacts[i];
    if (ci.surface != ContactSurface::membrane) continue;
    add_block<K>(cw.frames[i] * membrane_point_compliance(*cw.membrane_state, ci, cj) * cw.frames[j].transpose(), i, j, m,
                 cw.delassus.data());
  }
}

/// Contact i's diagonal block of W only (the tangent's definiteness check reads no more).
template <int K>
void fill_diagonal_block(ContactWorkspace& cw, int i) {
  const int m = static_cast<int>(cw.contacts.size());
  const Contact& ci = cw.contacts[i];
  store_block<K>(cw.frames[i] * point_pair_compliance(cw, ci, ci) * cw.frames[i].transpose(), i, i, m, cw.delassus.data());
  if (cw.membrane && ci.surface == ContactSurface::membrane)
    add_block<K>(cw.frames[i] * membrane_point_compliance(*cw.membrane_state, ci, ci) * cw.frames[i].transpose(), i, i, m,
                 cw.delassus.data());
}

}  // namespace

/// The factor's part of W: K^-1's blocks between the contacts' nodes and the contacts' frames.
/// No column of W is made yet (delassus_columns makes those a solve reads).
void prepare_delassus(ContactWorkspace& cw, const kernels::BlockTridiagonalFactor& factor) {
  kernels::translational_inverse_blocks(factor, cw.rows, cw.inverse_ws, cw.inverse_blocks.data());
  const int m = static_cast<int>(cw.contacts.size());
  for (int j = 0; j < m; ++j) cw.frames[j] = frame_rows(cw.contacts[j]);
  std::fill(cw.delassus_column_ready.begin(), cw.delassus_column_ready.begin() + m, 0);
}

/// W's diagonal blocks (after prepare_delassus).
void delassus_diagonal(ContactWorkspace& cw, int rows_per_contact) {
  for (int i = 0; i < static_cast<int>(cw.contacts.size()); ++i) {
    if (cw.delassus_column_ready[i]) continue;
    if (rows_per_contact == 3) fill_diagonal_block<3>(cw, i);
    else fill_diagonal_block<1>(cw, i);
  }
}

/// W's block columns of the contacts listed that are not made yet (after prepare_delassus).
void delassus_columns(ContactWorkspace& cw, int rows_per_contact, std::span<const int> contacts) {
  for (int j : contacts) {
    if (cw.delassus_column_ready[j]) continue;
    if (rows_per_contact == 3) fill_column<3>(cw, j);
    else fill_column<1>(cw, j);
    cw.delassus_column_ready[j] = 1;
  }
}

/// Every block column of W not made yet.
void delassus_all_columns(ContactWorkspace& cw, int rows_per_contact) {
  for (int j = 0; j < static_cast<int>(cw.contacts.size()); ++j) delassus_columns(cw, rows_per_contact, {&j, 1});
}

/// W = H K^-1 H^T (with the membrane's compliance), whole, in the contacts' frames.
void assemble_delassus(ContactWorkspace& cw, const kernels::BlockTridiagonalFactor& factor, int rows_per_contact) {
  prepare_delassus(cw, factor);
  delassus_all_columns(cw, rows_per_contact);
}

/// The membrane's compliance between two membrane contacts' surface points, G_ji = d u_j / d f_i
/// (3 x 3, mm/N): a force f_i on the membrane at contact i's point moves contact j's point.
Eigen::Matrix3d membrane_point_compliance(MembraneState& state, const Contact& cj, const Contact& ci) {
  Eigen::Matrix3d g = Eigen::Matrix3d::Zero();
  for (int b = 0; b < 3; ++b)
    for (int a = 0; a < 3; ++a) {
      const double w = cj.weights[b] * ci.weights[a];
      if (w != 0.0) g += w * state.compliance(cj.vertices[b], ci.vertices[a]);
    }
  return g;
}

/// The membrane's displacement at a membrane contact's surface point, from a field (kShellDofs
/// per vertex).
Eigen::Vector3d membrane_point_displacement(const Contact& c, const std::vector<double>& field) {
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a) {
    const double* ua = field.data() + kShellDofs * c.vertices[a];
    u += c.weights[a] * Eigen::Vector3d(ua[0], ua[1], ua[2]);
  }
  return u;
}

/// The displacement of contact c's centreline point under a nodal increment (6 per free node).
Eigen::Vector3d point_increment(const Contact& c, const std::vector<double>& d) {
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  for (int node : {c.element, c.element + 1}) {
    if (node == 0) continue;
    const double* di = d.data() + 6 * (node - 1);
    u += node_weight(c, node) * Eigen::Vector3d(di[0], di[1], di[2]);
  }
  return u;
}

/// The force of contact c on the implant from its row values (n, t1, t2).
Eigen::Vector3d contact_force(const Contact& c, const double* lambda, int rows_per_contact) {
  Eigen::Vector3d f = lambda[0] * c.normal;
  if (rows_per_contact == 3) f += lambda[1] * c.tangent1 + lambda[2] * c.tangent2;
  return f;
}

/// Adds H^T lambda (the contact forces on the nodes) into a 6-per-free-node vector with `sign`.
void add_contact_forces(const ContactWorkspace& cw, int rows_per_contact, double sign, std::vector<double>& out) {
  for (std::size_t i = 0; i < cw.contacts.size(); ++i) {
    const Contact& c = cw.contacts[i];
    const Eigen::Vector3d f = contact_force(c, cw.force.data() + i * rows_per_contact, rows_per_contact);
    for (int node : {c.element, c.element + 1}) {
      if (node == 0) continue;
      double* o = out.data() + 6 * (node - 1);
      for (int k = 0; k < 3; ++k) o[k] += sign * node_weight(c, node) * f[k];
    }
  }
}

}  // namespace cisim::contact_step
