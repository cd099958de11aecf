/// @file test_design.cpp
/// @brief Study designs: grid order, reproducible random designs, Latin hypercube strata, Sobol
/// points, distribution quantiles, and the tool tilt of repetitions.

#include "studies/design/design.hpp"
#include "studies/design/scene_patch.hpp"
#include "studies/design/study.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>

using namespace cisim;

namespace {

/// A study over the built-in insertion with the given design and parameter tables.
StudySpec study(const std::string& head, const std::string& parameters) {
  return parse_study_text(head + "\n" + parameters, "test-study.toml");
}

const std::string kUniformAngleFriction = R"(
[[parameter]]
path = "insertion.angle_deg"
distribution = "uniform"
min = 0.0
max = 80.0
[[parameter]]
path = "contact.friction"
distribution = "normal"
mean = 0.3
sd = 0.05
)";

}  // namespace

TEST_CASE("a grid is the product of its values, the last parameter fastest, each cell repeated", "[studies][design]") {
  const StudySpec s = study("[repetitions]\ncount = 3", R"(
[[parameter]]
path = "insertion.angle_deg"
range = [0.0, 85.0, 5.0]
[[parameter]]
path = "contact.friction"
values = [0.05, 0.1, 0.2, 0.3, 0.45, 0.6]
)");
  const auto runs = plan_runs(s);
  REQUIRE(s.samples == 18 * 6);
  REQUIRE(runs.size() == 18u * 6u * 3u);
  CHECK(runs[0].values == std::vector<double>{0.0, 0.05});
  CHECK(runs[3].values == std::vector<double>{0.0, 0.1});   // next cell: friction moves first
  CHECK(runs[3 * 6].values == std::vector<double>{5.0, 0.05});
  CHECK(runs.back().values == std::vector<double>{85.0, 0.6});  // the range ends exactly on 85
  CHECK(runs[7].cell == 2);
  CHECK(runs[7].repetition == 1);
  std::set<std::uint64_t> seeds;
  for (const auto& r : runs) seeds.insert(r.seed);
  CHECK(seeds.size() == runs.size());  // every run has its own stream
}

TEST_CASE("a random design is the same every time and changes with the study seed", "[studies][design]") {
  const StudySpec a = study("design = \"monte_carlo\"\nsamples = 200\nseed = 5", kUniformAngleFriction);
  const StudySpec b = study("design = \"monte_carlo\"\nsamples = 200\nseed = 5", kUniformAngleFriction);
  const StudySpec c = study("design = \"monte_carlo\"\nsamples = 200\nseed = 6", kUniformAngleFriction);
  const auto pa = design_points(a), pb = design_points(b), pc = design_points(c);
  CHECK(pa == pb);
  CHECK(pa != pc);
  // The draws follow their distributions: uniform on [0, 80] (mean 40, sd 23.1), normal (0.3, 0.05).
  double angle_sum = 0.0, friction_sum = 0.0, friction_sq = 0.0, angle_min = 1e9, angle_max = -1e9;
  for (std::size_t i = 0; i < 200; ++i) {
    angle_sum += pa[2 * i];
    angle_min = std::min(angle_min, pa[2 * i]);
    angle_max = std::max(angle_max, pa[2 * i]);
    friction_sum += pa[2 * i + 1];
    friction_sq += pa[2 * i + 1] * pa[2 * i + 1];
  }
  const double friction_mean = friction_sum / 200.0;
  const double friction_sd = std::sqrt(friction_sq / 200.0 - friction_mean * friction_mean);
  CHECK(angle_min >= 0.0);
  CHECK(angle_max <= 80.0);
  CHECK(angle_sum / 200.0 == Approx(40.0).margin(4.0 * 23.1 / std::sqrt(200.0)));
  CHECK(friction_mean == Approx(0.3).margin(4.0 * 0.05 / std::sqrt(200.0)));
  CHECK(friction_sd == Approx(0.05).epsilon(0.25));
}

TEST_CASE("a Latin hypercube uses each of its strata exactly once per parameter", "[studies][design]") {
  const StudySpec s = study("design = \"latin_hypercube\"\nsamples = 50", R"(
[[parameter]]
path = "insertion.angle_deg"
distribution = "uniform"
min = 0.0
max = 50.0
[[parameter]]
path = "contact.friction"
distribution = "uniform"
min = 0.0
max = 1.0
)");
  const auto p = design_points(s);
  std::set<int> angle_strata, friction_strata;
  for (std::size_t i = 0; i < 50; ++i) {
    angle_strata.insert(static_cast<int>(std::floor(p[2 * i])));              // strata 1 deg wide
    friction_strata.insert(static_cast<int>(std::floor(p[2 * i + 1] * 50.0)));  // strata 0.02 wide
  }
  CHECK(angle_strata.size() == 50u);
  CHECK(friction_strata.size() == 50u);
}

TEST_CASE("a Sobol design is the Sobol sequence after its origin", "[studies][design]") {
  const StudySpec s = study("design = \"sobol\"\nsamples = 4", R"(
[[parameter]]
path = "insertion.angle_deg"
distribution = "uniform"
min = 0.0
max = 80.0
[[parameter]]
path = "contact.friction"
distribution = "uniform"
min = 0.0
max = 1.0
)");
  const auto p = design_points(s);
  // The first Sobol points after (0, 0) in two dimensions: (1/2, 1/2), (3/4, 1/4), (1/4, 3/4), (3/8, 3/8).
  const double expected[8] = {40.0, 0.5, 60.0, 0.25, 20.0, 0.75, 30.0, 0.375};
  for (int i = 0; i < 8; ++i) CHECK(p[i] == Approx(expected[i]).margin(1e-12));
}

TEST_CASE("quantiles: uniform, normal and log-normal", "[studies][design]") {
  ParameterSpec p;
  p.distribution = Distribution::uniform;
  p.min = 2.0;
  p.max = 6.0;
  CHECK(quantile(p, 0.25) == Approx(3.0));
  p.distribution = Distribution::normal;
  p.mean = 1.0;
  p.sd = 2.0;
  CHECK(quantile(p, 0.5) == Approx(1.0));
  CHECK(quantile(p, 0.975) == Approx(1.0 + 2.0 * 1.959964).epsilon(1e-6));
  p.distribution = Distribution::log_normal;
  p.median = 250.0;
  p.sigma = 0.2;
  CHECK(quantile(p, 0.5) == Approx(250.0));
  CHECK(quantile(p, 0.8413447) == Approx(250.0 * std::exp(0.2)).epsilon(1e-6));
}

TEST_CASE("a log-uniform law puts each decade of a factor range equally often", "[studies][design]") {
  // The stress study's modulus x/÷ 100 (1e-2 .. 1e2): 40 Latin hypercube strata, 10 a decade.
  const StudySpec s = study("design = \"latin_hypercube\"\nsamples = 40", R"(
[[parameter]]
path = "implant.sections[0].youngs_modulus_MPa"
distribution = "log_uniform"
min = 0.1
max = 1000.0
)");
  const auto p = design_points(s);
  int per_decade[4] = {0, 0, 0, 0};
  for (double v : p) {
    REQUIRE(v >= 0.1);
    REQUIRE(v <= 1000.0);
    ++per_decade[std::min(3, static_cast<int>(std::floor(std::log10(v) + 1.0)))];
  }
  for (int d = 0; d < 4; ++d) CHECK(per_decade[d] == 10);
  ParameterSpec q;
  q.distribution = Distribution::log_uniform;
  q.min = 0.1;
  q.max = 1000.0;
  CHECK(quantile(q, 0.5) == Approx(10.0).epsilon(1e-12));  // the geometric mean
  CHECK(quantile(q, 0.25) == Approx(1.0).epsilon(1e-12));
  // Not positive: refused with the key.
  CHECK_THROWS_WITH(study("design = \"monte_carlo\"\nsamples = 4", R"(
[[parameter]]
path = "contact.friction"
distribution = "log_uniform"
min = 0.0
max = 1.0
)"), Catch::Contains("min") && Catch::Contains("must be > 0"));
}

TEST_CASE("repetitions of a cell share its values and differ only by their tilt", "[studies][design]") {
  const StudySpec s = study("[repetitions]\ncount = 4\ntool_tilt_sd_deg = 1.0", R"(
[[parameter]]
path = "contact.friction"
values = [0.1, 0.2]
)");
  const auto runs = plan_runs(s);
  REQUIRE(runs.size() == 8u);
  double tilt_sum = 0.0;
  for (int r = 0; r < 4; ++r) {
    CHECK(runs[r].values == runs[0].values);
    tilt_sum += runs[r].tilt_deg;
  }
  CHECK(runs[0].tilt_deg != runs[1].tilt_deg);
  CHECK(tilt_sum > 0.0);
  CHECK(tilt_sum < 4.0 * 4.0);  // |N(0, 1 deg)|: 4 sd would be very unlikely
}

TEST_CASE("a Saltelli design lays out A, AB_i, BA_i, B per base sample, as SALib does", "[studies][design][sensitivity]") {
  const StudySpec s = study("design = \"saltelli\"\nsamples = 8", kUniformAngleFriction);
  const std::size_t d = 2, per = 2 * d + 2;
  REQUIRE(s.base_samples == 8);
  REQUIRE(s.samples == 8 * static_cast<int>(per));
  REQUIRE(plan_runs(s).size() == 8 * per);
  const auto u = saltelli_unit_points(8, 2);
  REQUIRE(u.size() == 8 * per * d);
  std::set<double> a_column0;
  for (std::size_t n = 0; n < 8; ++n) {
    const double* r = u.data() + n * per * d;
    auto at = [&](std::size_t row, std::size_t j) { return r[row * d + j]; };
    const std::size_t b = per - 1;
    for (std::size_t i = 0; i < d; ++i) {
      for (std::size_t j = 0; j < d; ++j) {
        CHECK(at(1 + i, j) == (j == i ? at(b, j) : at(0, j)));      // AB_i: A with column i from B
        CHECK(at(1 + d + i, j) == (j == i ? at(0, j) : at(b, j)));  // BA_i: B with column i from A
      }
    }
    bool a_is_b = true;  // the first point after the origin (0.5 everywhere) would make A = B: skipped
    for (std::size_t j = 0; j < d; ++j) {
      a_is_b = a_is_b && at(0, j) == at(b, j);
      CHECK(at(0, j) > 0.0);
      CHECK(at(0, j) < 1.0);
    }
    CHECK_FALSE(a_is_b);
    a_column0.insert(at(0, 0));
  }
  CHECK(a_column0.size() == 8u);  // 8 distinct base samples
  // The study's values are the unit design through each parameter's quantile.
  const auto p = design_points(s);
  CHECK(p[0] == Approx(80.0 * u[0]).margin(1e-12));
  CHECK(p[1] == Approx(quantile(s.parameters[1], u[1])).margin(1e-12));
}

TEST_CASE("a Saltelli study with repetitions is refused: its estimators pair rows", "[studies][design][sensitivity]") {
  CHECK_THROWS_WITH(study("design = \"saltelli\"\nsamples = 4\n[repetitions]\ncount = 2", kUniformAngleFriction),
                    Catch::Contains("repetitions.count") && Catch::Contains("one run per design point"));
}
