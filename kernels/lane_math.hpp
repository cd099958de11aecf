#pragma once
/// @file lane_math.hpp
/// @brief The few math functions the beam kernel needs, for one double or one xsimd batch,
/// so that a single templated kernel body serves as the scalar reference and the SIMD path.

#include <xsimd/xsimd.hpp>

#include <algorithm>
#include <cmath>

namespace cisim::kernels {

using SimdBatch = xsimd::batch<double>;  ///< the widest double batch of the compile-time ISA

// One double.
inline double lane_sqrt(double x) { return std::sqrt(x); }
inline double lane_sin(double x) { return std::sin(x); }
inline double lane_cos(double x) { return std::cos(x); }
inline double lane_atan2(double y, double x) { return std::atan2(y, x); }
inline bool lane_less(double a, double c) { return a < c; }
inline double lane_select(bool mask, double a, double b) { return mask ? a : b; }

// One SIMD batch.
inline SimdBatch lane_sqrt(const SimdBatch& x) { return xsimd::sqrt(x); }
inline SimdBatch lane_sin(const SimdBatch& x) { return xsimd::sin(x); }
inline SimdBatch lane_cos(const SimdBatch& x) { return xsimd::cos(x); }
inline SimdBatch lane_atan2(const SimdBatch& y, const SimdBatch& x) { return xsimd::atan2(y, x); }
inline xsimd::batch_bool<double> lane_less(const SimdBatch& a, double c) { return a < SimdBatch(c); }
inline SimdBatch lane_select(const xsimd::batch_bool<double>& mask, const SimdBatch& a,
                             const SimdBatch& b) {
  return xsimd::select(mask, a, b);
}

}  // namespace cisim::kernels
