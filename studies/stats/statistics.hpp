#pragma once
/// @file statistics.hpp
/// @brief Summary statistics of a sample: count, mean, standard deviation, extremes, percentiles.

#include <cstdint>
#include <vector>

namespace cisim {

/// What /aggregate stores per cell and scalar.
struct SampleStatistics {
  std::int64_t count = 0;  ///< finite values in the sample (NaN values are left out)
  double mean = 0.0, std = 0.0, min = 0.0, max = 0.0;  ///< std: with n - 1 (0 for one value)
  double p05 = 0.0, p50 = 0.0, p95 = 0.0;              ///< linear between order statistics
};

/// The statistics of the finite values of `values` (all NaN when there are none).
SampleStatistics describe(std::vector<double> values);

/// The p-quantile (p in [0, 1]) of sorted values, interpolating linearly between the order
/// statistics at (n - 1) p (numpy's default, "linear").
double sorted_quantile(const std::vector<double>& sorted, double p);

}  // namespace cisim
