/// @file statistics.cpp
/// @brief Sample statistics with two-pass variance and linear percentiles.

#include "studies/stats/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cisim {

double sorted_quantile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = (static_cast<double>(sorted.size()) - 1.0) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

SampleStatistics describe(std::vector<double> values) {
  std::erase_if(values, [](double x) { return !std::isfinite(x); });
  SampleStatistics s;
  s.count = static_cast<std::int64_t>(values.size());
  if (values.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.mean = s.std = s.min = s.max = s.p05 = s.p50 = s.p95 = nan;
    return s;
  }
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  for (double x : values) sum += x;
  s.mean = sum / static_cast<double>(values.size());
  // Two passes: the sum of squared deviations does not cancel as sum(x^2) - n mean^2 would.
  double squares = 0.0;
  for (double x : values) squares += (x - s.mean) * (x - s.mean);
  s.std = values.size() > 1 ? std::sqrt(squares / static_cast<double>(values.size() - 1)) : 0.0;
  s.min = values.front();
  s.max = values.back();
  s.p05 = sorted_quantile(values, 0.05);
  s.p50 = sorted_quantile(values, 0.50);
  s.p95 = sorted_quantile(values, 0.95);
  return s;
}

}  // namespace cisim
