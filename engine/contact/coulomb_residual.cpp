/// @file coulomb_residual.cpp
/// @brief The contact solver's residual and its scales, and u = W lambda + b.
#include "engine/contact/coulomb_detail.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cisim::contact::detail {

using RowMajorMap = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
using VectorMap = Eigen::Map<const Eigen::VectorXd>;

ResidualScales residual_scales(const ContactProblem& p) {
  const int k = p.rows_per_contact;
  const int rows = p.rows();
  const double* w = p.delassus_mm_per_N.data();
  double sum_n = 0.0, sum_t = 0.0, max_penetration_mm = 0.0;
  for (int c = 0; c < p.contacts; ++c) {
    const long i = static_cast<long>(k) * c;
    sum_n += w[i * rows + i];
    if (k == 3) sum_t += 0.5 * (w[(i + 1) * rows + i + 1] + w[(i + 2) * rows + i + 2]);
    max_penetration_mm = std::max(max_penetration_mm, -p.free_displacement_mm[i]);
  }
  ResidualScales s;
  if (p.contacts > 0) {
    s.rho_n = p.contacts / sum_n;
    s.rho_t = k == 3 && sum_t > 0.0 ? p.contacts / sum_t : 0.0;
  }
  s.penetration_force_N = s.rho_n * max_penetration_mm;
  return s;
}

double residual_with_scales(const ContactProblem& p, const ResidualScales& s, const double* force,
                            const double* u, double force_floor_N, double* force_scale_out) {
  const int k = p.rows_per_contact;
  double max_force = 0.0, max_phi = 0.0;
  bool finite = true;
  for (int c = 0; c < p.contacts; ++c) {
    const double* l = force + static_cast<long>(k) * c;
    const double* uc = u + static_cast<long>(k) * c;
    const double phi_n = std::min(l[0], s.rho_n * uc[0]);
    double phi2 = phi_n * phi_n, force2 = l[0] * l[0];
    if (k == 3) {
      const double radius = std::max(0.0, p.friction[c] * l[0]);
      double z1 = l[1] - s.rho_t * uc[1];
      double z2 = l[2] - s.rho_t * uc[2];
      const double z_norm = norm2d(z1, z2);
      if (z_norm > radius) {
        const double scale = radius > 0.0 ? radius / z_norm : 0.0;
        z1 *= scale;
        z2 *= scale;
      }
      phi2 += (l[1] - z1) * (l[1] - z1) + (l[2] - z2) * (l[2] - z2);
      force2 += l[1] * l[1] + l[2] * l[2];
    }
    // std::min and std::max drop a NaN argument: test u itself.
    for (int j = 0; j < k; ++j) finite = finite && std::isfinite(uc[j]);
    finite = finite && std::isfinite(phi2) && std::isfinite(force2);
    max_phi = std::max(max_phi, phi2);
    max_force = std::max(max_force, force2);
  }
  const double scale = std::max({std::sqrt(max_force), s.penetration_force_N, force_floor_N});
  if (force_scale_out) *force_scale_out = scale;
  if (!finite || !std::isfinite(scale)) return std::numeric_limits<double>::quiet_NaN();
  if (max_phi == 0.0) return 0.0;
  return scale > 0.0 ? std::sqrt(max_phi) / scale : std::numeric_limits<double>::infinity();
}

void displacement_into(const ContactProblem& p, const double* force, double* u) {
  const int rows = p.rows();
  if (rows == 0) return;
  const RowMajorMap w(p.delassus_mm_per_N.data(), rows, rows);
  const VectorMap l(force, rows);
  for (int i = 0; i < rows; ++i) u[i] = p.free_displacement_mm[i] + w.row(i).dot(l);
}

void delassus_times(const ContactProblem& p, const double* x, double* out) {
  const int rows = p.rows();
  if (rows == 0) return;
  const RowMajorMap w(p.delassus_mm_per_N.data(), rows, rows);
  const VectorMap v(x, rows);
  for (int i = 0; i < rows; ++i) out[i] = w.row(i).dot(v);
}

}  // namespace cisim::contact::detail
