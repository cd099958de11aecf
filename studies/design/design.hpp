#pragma once
/// @file design.hpp
/// @brief Plans a study into runs: the design points (cells), each repeated, each run with its
/// own seed and tool tilt. Everything derives from (study seed, index), never from a thread or a
/// clock, so the plan is the same on every machine and for any number of threads.

#include "studies/design/study.hpp"

#include <cstdint>
#include <vector>

namespace cisim {

/// One run of a study.
struct RunPlan {
  std::int64_t run_id = 0;     ///< 0 .. runs - 1; cell * repetitions + repetition
  std::int64_t cell = 0;       ///< the design point
  int repetition = 0;
  std::uint64_t seed = 0;      ///< the run's random stream (from the study seed and run_id)
  std::vector<double> values;  ///< one per study parameter, in the key's unit (integers rounded)
  double tilt_deg = 0.0;       ///< the tool axis tilt of this repetition
  double tilt_direction_deg = 0.0;
};

/// The design points: cells x parameters values, row-major (cell c, parameter j at c * P + j).
/// Grid: the product of the values, the last parameter varying fastest. Monte Carlo: each cell
/// drawn from its own stream. Latin hypercube: each parameter's range cut into `samples` equally
/// likely strata, each used once, in a random order per parameter. Sobol: the first `samples`
/// points of the Sobol sequence (Joe-Kuo directions) after the origin, mapped through each distribution's quantile.
/// Saltelli (sensitivity): the Sobol sequence in 2D dimensions (after its first 2^ceil(log2 N)
/// points) gives each base sample a row A
/// (its first D) and B (its last D), laid out as SALib lays them: A, AB_1..AB_D, BA_1..BA_D, B
/// (AB_i: A with column i from B), 2D + 2 cells per base sample.
std::vector<double> design_points(const StudySpec& study);

/// The Saltelli design in the unit cube: base_samples (2 dims + 2) rows of dims probabilities,
/// row-major, in the layout above (what design_points maps through the quantiles).
std::vector<double> saltelli_unit_points(int base_samples, int dims);

/// Every run of a study, each made on demand from its id: it keeps the design points (cells x
/// parameters doubles), not a plan a run, so that a study of millions of runs stays small.
class StudyPlan {
 public:
  explicit StudyPlan(const StudySpec& study);
  /// Runs in the study: cells x repetitions.
  std::size_t size() const { return static_cast<std::size_t>(cells_) * static_cast<std::size_t>(repetitions_); }
  std::int64_t cells() const { return cells_; }
  int repetitions() const { return repetitions_; }
  /// The plan of run `run_id` (0 <= run_id < size()).
  RunPlan run(std::int64_t run_id) const;
  /// Parameter `j`'s value in design cell `cell`.
  double value(std::int64_t cell, std::size_t j) const {
    return points_[static_cast<std::size_t>(cell) * dims_ + j];
  }

 private:
  std::vector<double> points_;
  std::size_t dims_ = 0;
  std::int64_t cells_ = 0;
  int repetitions_ = 1;
  std::uint64_t seed_ = 0;
  double tilt_sd_deg_ = 0.0;
};

/// Every run of the study, in run_id order (StudyPlan's runs, all made).
std::vector<RunPlan> plan_runs(const StudySpec& study);

/// The 64-bit seed of stream `index` of a study seeded `study_seed` (SplitMix64 finalisers, so
/// that neighbouring indices give unrelated streams).
std::uint64_t stream_seed(std::uint64_t study_seed, std::uint64_t index);

/// The value of a parameter's distribution at probability u in (0, 1) (its quantile).
double quantile(const ParameterSpec& parameter, double u);

}  // namespace cisim
