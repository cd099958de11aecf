#pragma once
/// @file beam_element_core.hpp
/// @brief One geometrically exact (Simo-Reissner) 2-node beam element, written once for any
/// number type: a double (the scalar reference), an xsimd batch (one element per lane), or a
/// dual number over either (the exact tangent).
///
/// Formulation, and why: geometrically exact rather than corotational, because its strains are
/// computed from the total configuration through the SO(3) logarithm, so rotations of any size
/// are exact, a uniform-curvature arc is represented exactly (a tip moment closes the beam into
/// a circle whatever the mesh), and the energy is objective (a rigid motion changes nothing).
///   relative rotation  psi   = log(R_a^T R_b)                 (material frame of node a)
///   midpoint rotation  R_m   = R_a exp(psi / 2)
///   force strain       Gamma = R_m^T (x_b - x_a) / L0 - e1 - Gamma0
///   curvature          kappa = psi / L0 - kappa0
///   energy             U     = L0/2 (Gamma^T C_N Gamma + kappa^T C_M kappa)
/// One-point (midpoint) integration of a linear interpolation: free of shear locking, O(h^2).
/// The force is dU under spatial spin variations (R <- exp([dtheta]) R), so Newton updates
/// rotations as R <- exp([dtheta]) R and the tangent is the derivative of this force.
///
/// Degrees of freedom of an element, in order: x_a (3), theta_a (3), x_b (3), theta_b (3).

#include "kernels/dual.hpp"

namespace cisim::kernels {

template <class T>
struct Vec3 {
  T x, y, z;
};
template <class T>
struct Quat {
  T w, x, y, z;
};

template <class T>
inline Vec3<T> operator+(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
inline Vec3<T> operator-(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T, class C>
inline Vec3<T> scale(const Vec3<T>& a, const C& c) {
  return {a.x * c, a.y * c, a.z * c};
}
template <class T>
inline T dot(const Vec3<T>& a, const Vec3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
inline Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/// Hamilton product.
template <class T>
inline Quat<T> qmul(const Quat<T>& a, const Quat<T>& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
          a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
          a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
template <class T>
inline Quat<T> qconj(const Quat<T>& q) {
  return {q.w, -q.x, -q.y, -q.z};
}
/// Rotates v by the unit quaternion q (R v).
template <class T>
inline Vec3<T> rotate(const Quat<T>& q, const Vec3<T>& v) {
  const Vec3<T> u{q.x, q.y, q.z};
  const Vec3<T> t = scale(cross(u, v), T(2.0));
  return v + scale(t, q.w) + cross(u, t);
}
/// Rotates v by the inverse of q (R^T v).
template <class T>
inline Vec3<T> rotate_inverse(const Quat<T>& q, const Vec3<T>& v) {
  return rotate(qconj(q), v);
}

// Smooth functions of x^2 used by the SO(3) maps; Taylor series below a cut-off, where the
// closed forms lose digits (and are 0/0 at x = 0, which a straight rest state hits exactly).
inline constexpr double kSeriesCutoff = 1e-2;  // x^2; truncation error of the series < 1e-19

/// (1 - cos x) / x^2.
template <class T>
inline T so3_b(const T& x2) {
  const auto small = lane_less(value_of(x2), kSeriesCutoff);
  const T series = 0.5 + x2 * (-1.0 / 24 + x2 * (1.0 / 720 + x2 * (-1.0 / 40320 + x2 * (1.0 / 3628800))));
  const T x2c = lane_select(small, T(kSeriesCutoff), x2);
  const T x = lane_sqrt(x2c);
  const T h = lane_sin(x * 0.5) / x;  // 2 sin^2(x/2) / x^2 has no cancellation
  return lane_select(small, series, h * h * 2.0);
}
/// (x - sin x) / x^3.
template <class T>
inline T so3_d(const T& x2) {
  const auto small = lane_less(value_of(x2), kSeriesCutoff);
  const T series =
      1.0 / 6 + x2 * (-1.0 / 120 + x2 * (1.0 / 5040 + x2 * (-1.0 / 362880 + x2 * (1.0 / 39916800))));
  const T x2c = lane_select(small, T(kSeriesCutoff), x2);
  const T x = lane_sqrt(x2c);
  return lane_select(small, series, (x - lane_sin(x)) / (x2c * x));
}
/// (1 - (x/2) cot(x/2)) / x^2, the quadratic coefficient of the inverse Jacobian.
template <class T>
inline T so3_c(const T& x2) {
  const auto small = lane_less(value_of(x2), kSeriesCutoff);
  const T series =
      1.0 / 12 + x2 * (1.0 / 720 + x2 * (1.0 / 30240 + x2 * (1.0 / 1209600 + x2 * (1.0 / 47900160))));
  const T x2c = lane_select(small, T(kSeriesCutoff), x2);
  const T x = lane_sqrt(x2c);
  const T half = x * 0.5;
  return lane_select(small, series, (1.0 - half * lane_cos(half) / lane_sin(half)) / x2c);
}
/// atan2(s, w) / s for s = sqrt(s2) >= 0 and w >= 0 (a unit quaternion on the w >= 0 side).
template <class T>
inline T atan_ratio(const T& s2, const T& w) {
  const auto small = lane_less(value_of(s2), kSeriesCutoff * 1e-2);
  const T inv_w = 1.0 / w;
  const T t = s2 * inv_w * inv_w;
  const T series = inv_w * (1.0 + t * (-1.0 / 3 + t * (1.0 / 5 + t * (-1.0 / 7 + t * (1.0 / 9)))));
  const T s2c = lane_select(small, T(kSeriesCutoff * 1e-2), s2);
  const T s = lane_sqrt(s2c);
  return lane_select(small, series, lane_atan2(s, w) / s);
}

/// One element's nodes and section, for any number type T.
template <class T>
struct ElementInput {
  Vec3<T> xa, xb;
  Quat<T> qa, qb;
  T rest_length, axial_stiffness, shear_stiffness, torsion_stiffness, bending_stiffness;
  Vec3<T> rest_force_strain, rest_curvature;
};

/// Strains of one element: the relative rotation vector and the midpoint frame come with them.
template <class T>
struct ElementStrains {
  Vec3<T> psi;          ///< log(R_a^T R_b), material frame of a
  Quat<T> q_mid;        ///< R_m
  Vec3<T> force_strain; ///< Gamma + Gamma0 (before subtracting the rest value)
  Vec3<T> curvature;    ///< psi / L0 (before subtracting the rest value)
};

/// Computes the element's total strain measures (rest values not subtracted).
template <class T>
inline ElementStrains<T> element_strains(const Vec3<T>& xa, const Vec3<T>& xb, const Quat<T>& qa,
                                         Quat<T> qb, const T& rest_length) {
  // Relative rotation, kept on the w >= 0 side so that its angle is in [0, pi].
  Quat<T> qr = qmul(qconj(qa), qb);
  const auto flip = lane_less(value_of(qr.w), 0.0);
  qr = {lane_select(flip, -qr.w, qr.w), lane_select(flip, -qr.x, qr.x),
        lane_select(flip, -qr.y, qr.y), lane_select(flip, -qr.z, qr.z)};
  const Vec3<T> v{qr.x, qr.y, qr.z};
  const T ratio = atan_ratio(dot(v, v), qr.w);
  ElementStrains<T> s;
  s.psi = scale(v, ratio * 2.0);
  // Geodesic midpoint: sqrt(qr) = (1 + w, v) / |(1 + w, v)|, regular because w >= 0.
  const T one_w = qr.w + 1.0;
  const T inv_norm = 1.0 / lane_sqrt(one_w * 2.0);
  s.q_mid = qmul(qa, Quat<T>{one_w * inv_norm, v.x * inv_norm, v.y * inv_norm, v.z * inv_norm});
  const T inv_l = 1.0 / rest_length;
  s.force_strain = scale(rotate_inverse(s.q_mid, xb - xa), inv_l);
  s.curvature = scale(s.psi, inv_l);
  return s;
}

/// The element's internal force (gradient of its energy, 12 dofs) and energy.
template <class T>
inline void element_force(const ElementInput<T>& in, T force[12], T& energy) {
  const ElementStrains<T> s = element_strains(in.xa, in.xb, in.qa, in.qb, in.rest_length);
  const Vec3<T> gamma{s.force_strain.x - 1.0 - in.rest_force_strain.x,
                      s.force_strain.y - in.rest_force_strain.y,
                      s.force_strain.z - in.rest_force_strain.z};
  const Vec3<T> kappa = s.curvature - in.rest_curvature;
  // Material stress resultants: round sections, so one shear and one bending stiffness.
  const Vec3<T> n{in.axial_stiffness * gamma.x, in.shear_stiffness * gamma.y, in.shear_stiffness * gamma.z};
  const Vec3<T> m{in.torsion_stiffness * kappa.x, in.bending_stiffness * kappa.y,
                  in.bending_stiffness * kappa.z};
  energy = in.rest_length * 0.5 * (dot(gamma, n) + dot(kappa, m));

  const Vec3<T> d = in.xb - in.xa;
  const Vec3<T> n_spatial = rotate(s.q_mid, n);
  const Vec3<T> c = cross(n_spatial, d);  // couple of the force pair, d(U)/d(theta_mid)

  const Vec3<T>& psi = s.psi;
  const T theta2 = dot(psi, psi);
  const T coef_c = so3_c(theta2);
  // J_l^{-T}(psi) y = y + psi x y / 2 + C psi x (psi x y)
  auto inverse_jacobian_t = [&](const Vec3<T>& y) {
    const Vec3<T> py = cross(psi, y);
    return y + scale(py, T(0.5)) + scale(cross(psi, py), coef_c);
  };
  // J_l^T(psi/2) y = y - B phi x y + D phi x (phi x y), phi = psi / 2
  const Vec3<T> phi = scale(psi, T(0.5));
  const T phi2 = theta2 * 0.25;
  const T coef_b = so3_b(phi2);
  const T coef_d = so3_d(phi2);
  auto half_jacobian_t = [&](const Vec3<T>& y) {
    const Vec3<T> py = cross(phi, y);
    return y - scale(py, coef_b) + scale(cross(phi, py), coef_d);
  };
  // d(theta_mid) = d(theta_a) + 1/2 R_a J_l(psi/2) J_l^{-1}(psi) R_a^T (d(theta_b) - d(theta_a))
  const Vec3<T> c_a = rotate_inverse(in.qa, c);
  const Vec3<T> half_pc = scale(rotate(in.qa, inverse_jacobian_t(half_jacobian_t(c_a))), T(0.5));
  // d(psi) = J_l^{-1}(psi) R_a^T (d(theta_b) - d(theta_a)), so the moment is R_a J_l^{-T} m.
  const Vec3<T> moment = rotate(in.qa, inverse_jacobian_t(m));

  const Vec3<T> f_theta_b = half_pc + moment;
  const Vec3<T> f_theta_a = c - f_theta_b;
  const Vec3<T> parts[4] = {scale(n_spatial, T(-1.0)), f_theta_a, n_spatial, f_theta_b};
  for (int k = 0; k < 4; ++k) {
    force[3 * k + 0] = parts[k].x;
    force[3 * k + 1] = parts[k].y;
    force[3 * k + 2] = parts[k].z;
  }
}

/// Force, energy and the exact 12x12 tangent (row-major, d force_i / d dof_j) of one element.
///
/// Only 6 of the 12 columns are differentiated; the other 6 follow exactly from invariances:
/// the force depends on positions only through d = x_b - x_a, so d f / d x_a = -d f / d x_b;
/// and it is objective, so a spin w of the whole element (x -> x + w x x, both frames spun)
/// turns every 3-block of f by w: K_theta_a + K_theta_b + (d f / d d) [w]x d = w x f, i.e.
///   K_theta_a = -[f_k]x - K_theta_b + (d f / d d) [d]x   for each 3-block f_k of the force.
template <class S>
inline void element_force_tangent(const ElementInput<S>& in, S force[12], S tangent[144], S& energy) {
  using D = Dual<S, 6>;
  auto lift3 = [](const Vec3<S>& v) { return Vec3<D>{D(v.x), D(v.y), D(v.z)}; };
  // A spin perturbation exp([dtheta]) q = (1, dtheta/2) q to first order.
  const Quat<D> spin{D(S(1.0)), D::seed(S(0.0), 3) * 0.5, D::seed(S(0.0), 4) * 0.5, D::seed(S(0.0), 5) * 0.5};
  ElementInput<D> din{lift3(in.xa),
                      Vec3<D>{D::seed(in.xb.x, 0), D::seed(in.xb.y, 1), D::seed(in.xb.z, 2)},
                      Quat<D>{D(in.qa.w), D(in.qa.x), D(in.qa.y), D(in.qa.z)},
                      qmul(spin, Quat<D>{D(in.qb.w), D(in.qb.x), D(in.qb.y), D(in.qb.z)}),
                      D(in.rest_length),
                      D(in.axial_stiffness),
                      D(in.shear_stiffness),
                      D(in.torsion_stiffness),
                      D(in.bending_stiffness),
                      lift3(in.rest_force_strain),
                      lift3(in.rest_curvature)};
  D dforce[12];
  D denergy;
  element_force(din, dforce, denergy);
  energy = denergy.v;
  const Vec3<S> d = in.xb - in.xa;
  for (int i = 0; i < 12; ++i) {
    force[i] = dforce[i].v;
    S* row = tangent + 12 * i;
    for (int j = 0; j < 3; ++j) {
      row[6 + j] = dforce[i].d[j];       // d f / d x_b = d f / d d
      row[j] = -dforce[i].d[j];          // d f / d x_a
      row[9 + j] = dforce[i].d[3 + j];   // d f / d theta_b
    }
    // (d f_i / d d) [d]x: row vector g times the cross-product matrix of d.
    const S g0 = dforce[i].d[0], g1 = dforce[i].d[1], g2 = dforce[i].d[2];
    const S gd[3] = {g1 * d.z - g2 * d.y, g2 * d.x - g0 * d.z, g0 * d.y - g1 * d.x};
    for (int j = 0; j < 3; ++j) row[3 + j] = gd[j] - row[9 + j];
  }
  // -[f_k]x for each 3-block k of the force, on the theta_a columns.
  for (int k = 0; k < 4; ++k) {
    const S fx = force[3 * k], fy = force[3 * k + 1], fz = force[3 * k + 2];
    S* r0 = tangent + 12 * (3 * k) + 3;
    S* r1 = tangent + 12 * (3 * k + 1) + 3;
    S* r2 = tangent + 12 * (3 * k + 2) + 3;
    r0[1] = r0[1] + fz;
    r0[2] = r0[2] - fy;
    r1[0] = r1[0] - fz;
    r1[2] = r1[2] + fx;
    r2[0] = r2[0] + fy;
    r2[1] = r2[1] - fx;
  }
}

}  // namespace cisim::kernels
