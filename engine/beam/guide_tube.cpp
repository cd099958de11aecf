/// @file guide_tube.cpp
/// @brief The guide tube's penalty: which points it holds, their residual, stiffness and reaction.

#include "engine/beam/guide_tube.hpp"

#include <algorithm>

namespace cisim {
namespace {

/// A held point of the centreline: weights of two neighbouring nodes (b = a + 1; wb = 0 for a node),
/// and the share of the full penalty it carries.
struct HeldPoint {
  int a = 0;
  double wa = 1.0, wb = 0.0;
  double share = 1.0;
};

Eigen::Vector3d position(const BeamWorkspace& ws, int i) { return {ws.x[i], ws.y[i], ws.z[i]}; }

/// The node's tangent d1 (first column of its rotation).
Eigen::Vector3d tangent(const BeamWorkspace& ws, int i) {
  const double w = ws.qw[i], x = ws.qx[i], y = ws.qy[i], z = ws.qz[i];
  return {1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)};
}

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// Calls `visit(point)` for every held point: the nodes from the clamp that are still inside the
/// tube (axial coordinate from its end <= 0), then the point at its end on the crossing element.
/// That point's share is xi, its distance along the element from the inner node: a node just
/// inside the end is already held as a node, and at xi = 0 the point is that node again, so it
/// must not count twice. With the share the penalty on a node passing the end is continuous (k on
/// either side); with a share of 1 it fell from 2k to k as the node left, a jump in the residual
/// that Newton could not step over.
template <class Visit>
void for_each_held_point(const GuideTube& guide, const BeamWorkspace& ws, Visit&& visit) {
  const int nodes = ws.element_count + 1;
  auto axial = [&](int i) { return (position(ws, i) - guide.tip_mm).dot(guide.axis); };
  int last_inside = -1;
  while (last_inside + 1 < nodes && axial(last_inside + 1) <= 0.0) ++last_inside;
  for (int i = 1; i <= last_inside; ++i) visit(HeldPoint{i, 1.0, 0.0});
  if (last_inside < 0 || last_inside + 1 >= nodes) return;
  const double sa = axial(last_inside), sb = axial(last_inside + 1);  // sa <= 0 < sb
  const double xi = std::clamp(-sa / (sb - sa), 0.0, 1.0);
  visit(HeldPoint{last_inside, 1.0 - xi, xi, xi});
}

/// The held point's offset from the axis and the lateral part of its tangent.
void held_errors(const GuideTube& guide, const BeamWorkspace& ws, const HeldPoint& p, Eigen::Vector3d& offset,
                 Eigen::Vector3d& lateral) {
  const Eigen::Matrix3d lat = Eigen::Matrix3d::Identity() - guide.axis * guide.axis.transpose();
  Eigen::Vector3d x = p.wa * position(ws, p.a), d = p.wa * tangent(ws, p.a);
  if (p.wb != 0.0) {
    x += p.wb * position(ws, p.a + 1);
    d += p.wb * tangent(ws, p.a + 1);
  }
  offset = lat * (x - guide.tip_mm);
  lateral = lat * d;
}

/// The gradient of one held point's penalty energy at node `i` (weight w): force and moment.
void held_gradient(const GuideTube& guide, const BeamWorkspace& ws, int i, double w, const Eigen::Vector3d& offset,
                   const Eigen::Vector3d& lateral, Eigen::Vector3d& force, Eigen::Vector3d& moment) {
  force = w * guide.lateral_stiffness_N_mm * offset;
  moment = w * guide.angular_stiffness_N_mm * tangent(ws, i).cross(lateral);
}

}  // namespace

GuideTube make_guide_tube(const BeamModel& model, const Eigen::Vector3d& tip_mm, const Eigen::Vector3d& axis) {
  GuideTube g;
  g.tip_mm = tip_mm;
  g.axis = axis.normalized();
  double bending = 0.0;
  const BeamElements& e = model.elements;
  for (int k = 0; k < e.count(); ++k) bending = std::max(bending, e.bending_stiffness_N_mm2[k] / e.rest_length_mm[k]);
  g.lateral_stiffness_N_mm = 1e3 * stiffest_element_N_mm(e);
  g.angular_stiffness_N_mm = 1e3 * bending;
  return g;
}

void add_guide_residual(const GuideTube& guide, BeamWorkspace& ws) {
  for_each_held_point(guide, ws, [&](const HeldPoint& p) {
    Eigen::Vector3d offset, lateral, f, m;
    held_errors(guide, ws, p, offset, lateral);
    for (const auto& [node, w] : {std::pair{p.a, p.wa}, std::pair{p.a + 1, p.wb}}) {
      if (node == 0 || w == 0.0) continue;  // the clamp takes its share directly
      held_gradient(guide, ws, node, p.share * w, offset, lateral, f, m);
      double* r = ws.residual.data() + 6 * (node - 1);
      for (int k = 0; k < 3; ++k) {
        r[k] += f[k];
        r[3 + k] += m[k];
      }
    }
  });
}

double guide_energy_mJ(const GuideTube& guide, const BeamWorkspace& ws) {
  double sum = 0.0;
  for_each_held_point(guide, ws, [&](const HeldPoint& p) {
    Eigen::Vector3d offset, lateral;
    held_errors(guide, ws, p, offset, lateral);
    sum += 0.5 * p.share * (guide.lateral_stiffness_N_mm * offset.squaredNorm() + guide.angular_stiffness_N_mm * lateral.squaredNorm());
  });
  return sum;
}

void add_guide_stiffness(const GuideTube& guide, BeamWorkspace& ws) {
  const Eigen::Matrix3d lat = Eigen::Matrix3d::Identity() - guide.axis * guide.axis.transpose();
  auto& K = ws.stiffness;
  for_each_held_point(guide, ws, [&](const HeldPoint& p) {
    const int nodes[2] = {p.a, p.a + 1};
    const double w[2] = {p.wa, p.wb};
    Eigen::Matrix3d spin[2];
    for (int s = 0; s < 2; ++s)
      if (w[s] != 0.0) spin[s] = cross_matrix(tangent(ws, nodes[s]));
    for (int s = 0; s < 2; ++s) {
      if (nodes[s] == 0 || w[s] == 0.0) continue;
      for (int t = 0; t < 2; ++t) {
        if (nodes[t] == 0 || w[t] == 0.0) continue;
        Block6 b = Block6::Zero();
        const double ww = p.share * w[s] * w[t];
        b.topLeftCorner<3, 3>() = guide.lateral_stiffness_N_mm * ww * lat;
        b.bottomRightCorner<3, 3>() = -guide.angular_stiffness_N_mm * ww * spin[s] * lat * spin[t];
        const int rs = nodes[s] - 1, rt = nodes[t] - 1;
        if (rs == rt) K.diagonal[rs] += b;
        else if (rt == rs + 1) K.upper[rs] += b;
        else K.lower[rt] += b;
      }
    }
  });
}

GuideReaction guide_reaction(const GuideTube& guide, const BeamWorkspace& ws, const Eigen::Vector3d& about_mm) {
  GuideReaction out;
  for_each_held_point(guide, ws, [&](const HeldPoint& p) {
    if (p.wb == 0.0) ++out.held_nodes;
    Eigen::Vector3d offset, lateral, f, m;
    held_errors(guide, ws, p, offset, lateral);
    for (const auto& [node, w] : {std::pair{p.a, p.wa}, std::pair{p.a + 1, p.wb}}) {
      if (node == 0 || w == 0.0) continue;
      held_gradient(guide, ws, node, p.share * w, offset, lateral, f, m);
      out.force_N -= f;  // the guide pushes against the penalty's gradient
      out.moment_N_mm -= m + (position(ws, node) - about_mm).cross(f);
    }
  });
  return out;
}

}  // namespace cisim
