#pragma once
/// @file dual.hpp
/// @brief Forward-mode dual numbers with N derivative directions over a lane type
/// (double or an xsimd batch): the beam tangent is the exact derivative of the beam force.
///
/// Why automatic differentiation: the consistent tangent of a geometrically exact beam
/// involves derivatives of the SO(3) logarithm and its Jacobians; differentiating the
/// (hand-derived, tested) force exactly removes a whole class of algebra mistakes and
/// keeps Newton quadratic.

#include "kernels/lane_math.hpp"

#include <array>
#include <type_traits>

namespace cisim::kernels {

/// A value and its derivatives along N directions.
template <class S, int N>
struct Dual {
  S v{};
  std::array<S, N> d{};

  Dual() = default;
  Dual(const S& value) : v(value) {  // NOLINT: implicit from a constant, derivatives zero
    d.fill(S(0.0));
  }
  /// The i-th seed direction: value `value`, derivative 1 along direction i.
  static Dual seed(const S& value, int i) {
    Dual r(value);
    r.d[i] = S(1.0);
    return r;
  }
};

template <class S, int N>
inline Dual<S, N> operator+(const Dual<S, N>& a, const Dual<S, N>& b) {
  Dual<S, N> r;
  r.v = a.v + b.v;
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] + b.d[i];
  return r;
}
template <class S, int N>
inline Dual<S, N> operator-(const Dual<S, N>& a, const Dual<S, N>& b) {
  Dual<S, N> r;
  r.v = a.v - b.v;
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] - b.d[i];
  return r;
}
template <class S, int N>
inline Dual<S, N> operator-(const Dual<S, N>& a) {
  Dual<S, N> r;
  r.v = -a.v;
  for (int i = 0; i < N; ++i) r.d[i] = -a.d[i];
  return r;
}
template <class S, int N>
inline Dual<S, N> operator*(const Dual<S, N>& a, const Dual<S, N>& b) {
  Dual<S, N> r;
  r.v = a.v * b.v;
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * b.v + a.v * b.d[i];
  return r;
}
template <class S, int N>
inline Dual<S, N> operator/(const Dual<S, N>& a, const Dual<S, N>& b) {
  Dual<S, N> r;
  const S inv = S(1.0) / b.v;
  r.v = a.v * inv;
  for (int i = 0; i < N; ++i) r.d[i] = (a.d[i] - r.v * b.d[i]) * inv;
  return r;
}
// Mixed with a constant of the lane type; the constant's type is not deduced, so a plain double
// converts to the lane type (a broadcast for SIMD batches).
template <class S, int N>
inline Dual<S, N> operator*(const Dual<S, N>& a, const std::type_identity_t<S>& c) {
  Dual<S, N> r;
  r.v = a.v * c;
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * c;
  return r;
}
template <class S, int N>
inline Dual<S, N> operator*(const std::type_identity_t<S>& c, const Dual<S, N>& a) {
  return a * c;
}
template <class S, int N>
inline Dual<S, N> operator+(const Dual<S, N>& a, const std::type_identity_t<S>& c) {
  Dual<S, N> r = a;
  r.v = a.v + c;
  return r;
}
template <class S, int N>
inline Dual<S, N> operator+(const std::type_identity_t<S>& c, const Dual<S, N>& a) {
  return a + c;
}
template <class S, int N>
inline Dual<S, N> operator-(const Dual<S, N>& a, const std::type_identity_t<S>& c) {
  Dual<S, N> r = a;
  r.v = a.v - c;
  return r;
}
template <class S, int N>
inline Dual<S, N> operator-(const std::type_identity_t<S>& c, const Dual<S, N>& a) {
  Dual<S, N> r = -a;
  r.v = c - a.v;
  return r;
}
template <class S, int N>
inline Dual<S, N> operator/(const Dual<S, N>& a, const std::type_identity_t<S>& c) {
  return a * (S(1.0) / c);
}
template <class S, int N>
inline Dual<S, N> operator/(const std::type_identity_t<S>& c, const Dual<S, N>& b) {
  return Dual<S, N>(c) / b;
}

/// Applies a scalar function with value f and derivative df (both already evaluated).
template <class S, int N>
inline Dual<S, N> chain(const Dual<S, N>& a, const S& f, const S& df) {
  Dual<S, N> r;
  r.v = f;
  for (int i = 0; i < N; ++i) r.d[i] = df * a.d[i];
  return r;
}

template <class S, int N>
inline Dual<S, N> lane_sqrt(const Dual<S, N>& a) {
  const S s = lane_sqrt(a.v);
  return chain(a, s, S(0.5) / s);
}
template <class S, int N>
inline Dual<S, N> lane_sin(const Dual<S, N>& a) {
  return chain(a, lane_sin(a.v), lane_cos(a.v));
}
template <class S, int N>
inline Dual<S, N> lane_cos(const Dual<S, N>& a) {
  return chain(a, lane_cos(a.v), -lane_sin(a.v));
}
template <class S, int N>
inline Dual<S, N> lane_atan2(const Dual<S, N>& y, const Dual<S, N>& x) {
  Dual<S, N> r;
  r.v = lane_atan2(y.v, x.v);
  const S inv = S(1.0) / (x.v * x.v + y.v * y.v);
  for (int i = 0; i < N; ++i) r.d[i] = (x.v * y.d[i] - y.v * x.d[i]) * inv;
  return r;
}
/// Lane-wise choice by a mask on values; the derivatives follow the chosen argument.
template <class S, int N, class M>
inline Dual<S, N> lane_select(const M& mask, const Dual<S, N>& a, const Dual<S, N>& b) {
  Dual<S, N> r;
  r.v = lane_select(mask, a.v, b.v);
  for (int i = 0; i < N; ++i) r.d[i] = lane_select(mask, a.d[i], b.d[i]);
  return r;
}

/// The value part of a lane or dual number (for branch masks).
inline double value_of(double x) { return x; }
inline const SimdBatch& value_of(const SimdBatch& x) { return x; }
template <class S, int N>
inline const S& value_of(const Dual<S, N>& x) {
  return x.v;
}

}  // namespace cisim::kernels
