/// @file design.cpp
/// @brief Grid, Monte Carlo, Latin hypercube, Sobol and Saltelli designs, and the run plan.

#include "studies/design/design.hpp"

#include <boost/math/distributions/normal.hpp>
#include <boost/random/sobol.hpp>
#include <pcg_random.hpp>

#include <cmath>
#include <numeric>

namespace cisim {
namespace {

/// Streams of a study: design cells and runs use disjoint index ranges.
constexpr std::uint64_t kCellStreams = 1ull << 62;
constexpr std::uint64_t kPermutationStreams = 3ull << 61;

/// SplitMix64's finaliser: a bijective 64-bit mix.
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// A double strictly inside (0, 1) from the generator's top 53 bits.
double open_unit(pcg64& rng) {
  const std::uint64_t bits = rng() >> 11;
  return (static_cast<double>(bits) + 0.5) * 0x1.0p-53;
}

/// The generator of stream `index`.
pcg64 stream(std::uint64_t study_seed, std::uint64_t index) { return pcg64(stream_seed(study_seed, index)); }

/// Rounds integer keys.
double as_key_value(const ParameterSpec& p, double x) { return p.integer ? std::round(x) : x; }

/// Grid: the product of the values, the last parameter fastest.
std::vector<double> grid_points(const StudySpec& study) {
  const std::size_t dims = study.parameters.size();
  const std::size_t cells = static_cast<std::size_t>(study.samples);
  std::vector<double> points(cells * dims);
  for (std::size_t c = 0; c < cells; ++c) {
    std::size_t rest = c;
    for (std::size_t j = dims; j-- > 0;) {
      const auto& values = study.parameters[j].values;
      points[c * dims + j] = values[rest % values.size()];
      rest /= values.size();
    }
  }
  return points;
}

/// Probabilities u in (0, 1)^dims per cell for the random designs.
std::vector<double> unit_points(const StudySpec& study) {
  const std::size_t dims = study.parameters.size();
  if (study.design == DesignKind::saltelli) return saltelli_unit_points(study.base_samples, static_cast<int>(dims));
  const std::size_t cells = static_cast<std::size_t>(study.samples);
  std::vector<double> u(cells * dims);
  if (study.design == DesignKind::sobol) {
    // Boost's sequence starts after the origin (whose normal quantiles would be infinite).
    boost::random::sobol_engine<std::uint32_t, 32> sobol(dims);
    for (double& x : u) x = static_cast<double>(sobol()) * 0x1.0p-32;
    return u;
  }
  for (std::size_t c = 0; c < cells; ++c) {
    pcg64 rng = stream(study.seed, kCellStreams + c);
    for (std::size_t j = 0; j < dims; ++j) u[c * dims + j] = open_unit(rng);
  }
  if (study.design == DesignKind::latin_hypercube) {
    // Stratum perm[c] of cells equally likely strata, at the cell's own offset inside it.
    for (std::size_t j = 0; j < dims; ++j) {
      std::vector<std::uint64_t> perm(cells);
      std::iota(perm.begin(), perm.end(), 0);
      pcg64 rng = stream(study.seed, kPermutationStreams + j);
      for (std::size_t i = cells; i-- > 1;) std::swap(perm[i], perm[rng(static_cast<std::uint64_t>(i + 1))]);
      for (std::size_t c = 0; c < cells; ++c) {
        u[c * dims + j] = (static_cast<double>(perm[c]) + u[c * dims + j]) / static_cast<double>(cells);
      }
    }
  }
  return u;
}

}  // namespace

std::vector<double> saltelli_unit_points(int base_samples, int dims) {
  const auto d = static_cast<std::size_t>(dims);
  const std::size_t rows_per_sample = 2 * d + 2;
  std::vector<double> u(static_cast<std::size_t>(base_samples) * rows_per_sample * d);
  // Boost's sequence starts after the origin (whose normal quantiles would be infinite). Its
  // first point is 0.5 in every dimension, which makes A = B; the design skips the first
  // 2^ceil(log2 N) points, so that it starts on a power of two, where the sequence is balanced.
  boost::random::sobol_engine<std::uint32_t, 32> sobol(2 * d);
  std::uint64_t skip = 1;
  while (skip < static_cast<std::uint64_t>(base_samples)) skip *= 2;
  sobol.discard(skip * 2 * d);
  std::vector<double> ab(2 * d);
  for (std::size_t n = 0; n < static_cast<std::size_t>(base_samples); ++n) {
    for (double& x : ab) x = static_cast<double>(sobol()) * 0x1.0p-32;
    double* rows = u.data() + n * rows_per_sample * d;
    auto row = [&](std::size_t r) { return rows + r * d; };
    for (std::size_t j = 0; j < d; ++j) {
      row(0)[j] = ab[j];                   // A
      row(rows_per_sample - 1)[j] = ab[d + j];  // B
    }
    for (std::size_t i = 0; i < d; ++i) {
      for (std::size_t j = 0; j < d; ++j) {
        row(1 + i)[j] = j == i ? ab[d + j] : ab[j];      // AB_i: A with column i from B
        row(1 + d + i)[j] = j == i ? ab[j] : ab[d + j];  // BA_i: B with column i from A
      }
    }
  }
  return u;
}

std::uint64_t stream_seed(std::uint64_t study_seed, std::uint64_t index) {
  return mix64(mix64(study_seed) ^ (index * 0x9e3779b97f4a7c15ull + 0x632be59bd9b4e019ull));
}

double quantile(const ParameterSpec& p, double u) {
  switch (p.distribution) {
    case Distribution::uniform: return p.min + u * (p.max - p.min);
    case Distribution::normal:
      return boost::math::quantile(boost::math::normal_distribution<double>(p.mean, p.sd), u);
    case Distribution::log_normal:
      return p.median * std::exp(p.sigma * boost::math::quantile(boost::math::normal_distribution<double>(), u));
    case Distribution::log_uniform: return std::exp(std::log(p.min) + u * (std::log(p.max) - std::log(p.min)));
  }
  return std::nan("");
}

std::vector<double> design_points(const StudySpec& study) {
  if (study.design == DesignKind::grid) return grid_points(study);
  std::vector<double> points = unit_points(study);
  const std::size_t dims = study.parameters.size();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const ParameterSpec& p = study.parameters[i % dims];
    points[i] = as_key_value(p, quantile(p, points[i]));
  }
  return points;
}

StudyPlan::StudyPlan(const StudySpec& study)
    : points_(design_points(study)),
      dims_(study.parameters.size()),
      cells_(study.samples),
      repetitions_(study.repetitions.count),
      seed_(study.seed),
      tilt_sd_deg_(study.repetitions.tool_tilt_sd_deg) {}

RunPlan StudyPlan::run(std::int64_t run_id) const {
  RunPlan run;
  run.run_id = run_id;
  run.cell = run_id / repetitions_;
  run.repetition = static_cast<int>(run_id % repetitions_);
  run.seed = stream_seed(seed_, static_cast<std::uint64_t>(run_id));
  const auto first = points_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(run.cell) * dims_);
  run.values.assign(first, first + static_cast<std::ptrdiff_t>(dims_));
  if (tilt_sd_deg_ > 0.0) {
    ParameterSpec unit_normal;
    unit_normal.distribution = Distribution::normal;
    unit_normal.sd = 1.0;
    pcg64 rng(run.seed);
    run.tilt_deg = std::abs(quantile(unit_normal, open_unit(rng))) * tilt_sd_deg_;
    run.tilt_direction_deg = 360.0 * open_unit(rng);
  }
  return run;
}

std::vector<RunPlan> plan_runs(const StudySpec& study) {
  const StudyPlan plan(study);
  std::vector<RunPlan> runs;
  runs.reserve(plan.size());
  for (std::size_t id = 0; id < plan.size(); ++id) runs.push_back(plan.run(static_cast<std::int64_t>(id)));
  return runs;
}

}  // namespace cisim
