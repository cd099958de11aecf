/// @file study_toml.cpp
/// @brief Reads study files (TOML) into a validated StudySpec; the built-in study; the resolved
/// study as JSON.

#include "engine/scene/edit_distance.hpp"
#include "engine/scene/scene_units.hpp"
#include "engine/scene/toml_guard.hpp"
#include "studies/design/scene_patch.hpp"
#include "studies/design/study.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

namespace cisim {

const char* design_name(DesignKind kind) {
  switch (kind) {
    case DesignKind::grid: return "grid";
    case DesignKind::monte_carlo: return "monte_carlo";
    case DesignKind::latin_hypercube: return "latin_hypercube";
    case DesignKind::sobol: return "sobol";
    case DesignKind::saltelli: return "saltelli";
  }
  return "?";
}

const char* distribution_name(Distribution distribution) {
  switch (distribution) {
    case Distribution::uniform: return "uniform";
    case Distribution::normal: return "normal";
    case Distribution::log_normal: return "log_normal";
    case Distribution::log_uniform: return "log_uniform";
  }
  return "?";
}

const std::string& default_study_toml() {
  static const std::string text = R"toml(# cisim study: the built-in sensitivity study.
# Every run is the built-in insertion (`cisim example-scene`) with the values below set.
title = "Built-in study: insertion angle 0-80 deg toward the membrane x friction 0.05-0.6, 2 perturbed repetitions"
seed = 20161017                    # every random number of the study derives from it
design = "grid"                    # grid | monte_carlo | latin_hypercube | sobol | saltelli

[repetitions]
count = 2                          # runs per (angle, friction) cell
tool_tilt_sd_deg = 1.0             # each run's axis tilted by |N(0, 1 deg)| in a random direction

[[parameter]]
path = "insertion.angle_deg"
range = [0.0, 80.0, 10.0]          # start, stop (inclusive), step: 9 angles

[[parameter]]
path = "contact.friction"
values = [0.05, 0.1, 0.2, 0.3, 0.45, 0.6]

[[parameter]]
path = "insertion.azimuth_deg"     # the tool tilts from the roof's side, where the basilar
values = [-90.0]                   # membrane is: the seed's Fig. 7 (wall and membrane forces)
)toml";
  return text;
}

std::string units_of_key(const std::string& path) { return unit_display_of_key(path); }

namespace {

/// Where the study text came from.
struct Source {
  std::string name;
  std::filesystem::path directory;  ///< where a relative scene path starts
};

/// Throws SceneError at a node of the study file.
[[noreturn]] void fail(const Source& src, const toml::node* at, const std::string& key, const std::string& reason) {
  const toml::source_position pos = at != nullptr ? at->source().begin : toml::source_position{};
  throw SceneError(src.name, static_cast<int>(pos.line), static_cast<int>(pos.column), key, reason);
}

/// Refuses keys of `table` outside `allowed`, suggesting the nearest one.
void check_keys(const toml::table& table, std::initializer_list<std::string_view> allowed, const std::string& path,
                const Source& src) {
  for (const auto& [key, node] : table) {
    const std::string_view name = key.str();
    if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
    std::string hint;
    for (std::string_view candidate : allowed)
      if (edit_distance(name, candidate) <= 2) hint = fmt::format(" (did you mean '{}'?)", candidate);
    std::string keys;
    for (std::string_view candidate : allowed) keys += (keys.empty() ? "" : ", ") + std::string(candidate);
    const toml::source_position at = key.source().begin;
    throw SceneError(src.name, static_cast<int>(at.line), static_cast<int>(at.column),
         path.empty() ? std::string(name) : path + "." + std::string(name),
         fmt::format("unknown key{}; a study {} accepts: {}", hint, path.empty() ? "file" : "[" + path + "]", keys));
  }
}

/// A finite number (integer or float) at `key`, or nullopt when absent.
std::optional<double> number(const toml::table& table, std::string_view key, const std::string& path,
                             const Source& src) {
  const toml::node* node = table.get(key);
  if (node == nullptr) return std::nullopt;
  double x = 0.0;
  if (const auto* f = node->as_floating_point()) {
    x = f->get();
  } else if (const auto* i = node->as_integer()) {
    x = static_cast<double>(i->get());
  } else {
    fail(src, node, path, "expected a number");
  }
  if (!std::isfinite(x)) fail(src, node, path, fmt::format("must be finite, not {}", x));
  return x;
}

/// A number that must be there.
double required_number(const toml::table& table, std::string_view key, const std::string& path, const Source& src,
                       const std::string& why) {
  const auto x = number(table, key, path, src);
  if (!x) fail(src, &table, path, fmt::format("missing ({})", why));
  return *x;
}

/// A string at `key`, or nullopt when absent.
std::optional<std::string> text(const toml::table& table, std::string_view key, const std::string& path,
                                const Source& src) {
  const toml::node* node = table.get(key);
  if (node == nullptr) return std::nullopt;
  const auto* s = node->as_string();
  if (s == nullptr) fail(src, node, path, "expected a string");
  return s->get();
}

/// The grid values of a parameter: `values = [...]` or `range = [start, stop, step]`.
std::vector<double> grid_values(const toml::table& p, const std::string& path, const Source& src) {
  const toml::node* values = p.get("values");
  const toml::node* range = p.get("range");
  if ((values != nullptr) == (range != nullptr)) {
    fail(src, &p, path, "a grid parameter needs exactly one of 'values = [...]' and 'range = [start, stop, step]'");
  }
  std::vector<double> out;
  const toml::node* given = values != nullptr ? values : range;
  const auto* array = given->as_array();
  if (array == nullptr || array->empty()) {
    fail(src, given, path + (values ? ".values" : ".range"), "expected a non-empty array of numbers");
  }
  std::vector<double> numbers;
  for (const toml::node& n : *array) {
    const double x = n.is_floating_point() ? n.as_floating_point()->get()
                     : n.is_integer()      ? static_cast<double>(n.as_integer()->get())
                                           : std::nan("");
    if (!std::isfinite(x)) fail(src, &n, path + (values ? ".values" : ".range"), "expected finite numbers only");
    numbers.push_back(x);
  }
  if (values != nullptr) return numbers;
  if (numbers.size() != 3) fail(src, range, path + ".range", "expected [start, stop, step]");
  const double start = numbers[0], stop = numbers[1], step = numbers[2];
  if (!(step > 0.0)) fail(src, range, path + ".range", fmt::format("the step must be > 0, not {}", step));
  if (stop < start) fail(src, range, path + ".range", fmt::format("stop {} is below start {}", stop, start));
  // Each value from its index, not by accumulation, so that 85 stays 85.
  // Counted in double first: a span of 1e20 steps does not fit an integer.
  const double values_count = std::floor((stop - start) / step + 1e-9) + 1.0;
  if (!(values_count <= 1e6)) fail(src, range, path + ".range", fmt::format("{:.4g} values: more than 10^6", values_count));
  const long long count = static_cast<long long>(values_count);
  for (long long k = 0; k < count; ++k) out.push_back(start + static_cast<double>(k) * step);
  return out;
}

/// The closest numeric path of the base scene to a misspelt one.
std::string path_hint(const std::string& path, const ScenePatcher& base) {
  std::string best;
  std::size_t best_distance = 4;
  for (const std::string& candidate : base.numeric_paths()) {
    const std::size_t d = edit_distance(path, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  return best.empty() ? std::string() : fmt::format(" (did you mean '{}'?)", best);
}

/// Reads one [[parameter]] table.
ParameterSpec read_parameter(const toml::table& p, std::size_t index, DesignKind design, const ScenePatcher& base,
                             const StudySpec& study, const Source& src) {
  const std::string path = fmt::format("parameter[{}]", index);
  check_keys(p, {"path", "values", "range", "distribution", "min", "max", "mean", "sd", "median", "sigma"}, path, src);
  ParameterSpec spec;
  const auto scene_path = text(p, "path", path + ".path", src);
  if (!scene_path) fail(src, &p, path, "missing 'path' (the scene key to vary, e.g. \"insertion.angle_deg\")");
  spec.path = *scene_path;
  if (!base.has_number(spec.path, &spec.integer)) {
    fail(src, p.get("path"), path + ".path",
         fmt::format("'{}' is not a number in the base scene ({}){}; name a key as `cisim example-scene` "
                     "spells it, e.g. \"insertion.angle_deg\" or \"implant.sections[0].youngs_modulus_MPa\"",
                     spec.path, study.scene_source, path_hint(spec.path, base)));
  }
  if (design == DesignKind::grid) {
    for (std::string_view k : {"distribution", "min", "max", "mean", "sd", "median", "sigma"})
      if (p.get(k) != nullptr) fail(src, p.get(k), path + "." + std::string(k), "a grid design takes values or a range, not a distribution");
    spec.values = grid_values(p, path, src);
    for (double v : spec.values)
      if (spec.integer && v != std::round(v))
        fail(src, &p, path, fmt::format("'{}' is an integer; {} is not", spec.path, v));
    return spec;
  }
  for (std::string_view k : {"values", "range"})
    if (p.get(k) != nullptr) fail(src, p.get(k), path + "." + std::string(k), fmt::format("a {} design draws values from a distribution; give 'distribution'", design_name(design)));
  const std::string dist = text(p, "distribution", path + ".distribution", src).value_or("");
  const std::string need = "a random design's parameter";
  if (dist == "uniform") {
    spec.distribution = Distribution::uniform;
    spec.min = required_number(p, "min", path + ".min", src, need + " with distribution \"uniform\" needs min and max");
    spec.max = required_number(p, "max", path + ".max", src, need + " with distribution \"uniform\" needs min and max");
    if (!(spec.max > spec.min)) fail(src, p.get("max"), path + ".max", fmt::format("must be above min = {}", spec.min));
  } else if (dist == "normal") {
    spec.distribution = Distribution::normal;
    spec.mean = required_number(p, "mean", path + ".mean", src, need + " with distribution \"normal\" needs mean and sd");
    spec.sd = required_number(p, "sd", path + ".sd", src, need + " with distribution \"normal\" needs mean and sd");
    if (!(spec.sd > 0.0)) fail(src, p.get("sd"), path + ".sd", "must be > 0");
  } else if (dist == "log_normal") {
    spec.distribution = Distribution::log_normal;
    spec.median = required_number(p, "median", path + ".median", src, need + " with distribution \"log_normal\" needs median and sigma");
    spec.sigma = required_number(p, "sigma", path + ".sigma", src, need + " with distribution \"log_normal\" needs median and sigma");
    if (!(spec.median > 0.0)) fail(src, p.get("median"), path + ".median", "must be > 0");
    if (!(spec.sigma > 0.0)) fail(src, p.get("sigma"), path + ".sigma", "must be > 0 (the sd of the value's logarithm)");
  } else if (dist == "log_uniform") {  // a factor's range, such as x/÷ 100: each decade equally likely
    spec.distribution = Distribution::log_uniform;
    spec.min = required_number(p, "min", path + ".min", src, need + " with distribution \"log_uniform\" needs min and max");
    spec.max = required_number(p, "max", path + ".max", src, need + " with distribution \"log_uniform\" needs min and max");
    if (!(spec.min > 0.0)) fail(src, p.get("min"), path + ".min", "must be > 0 (a log-uniform law is over positive values)");
    if (!(spec.max > spec.min)) fail(src, p.get("max"), path + ".max", fmt::format("must be above min = {}", spec.min));
  } else {
    fail(src, p.get("distribution") != nullptr ? p.get("distribution") : &p, path + ".distribution",
         fmt::format("{}; expected \"uniform\", \"normal\", \"log_normal\" or \"log_uniform\"",
                     dist.empty() ? "missing" : fmt::format("unknown distribution '{}'", dist)));
  }
  return spec;
}

/// The value a random parameter's distribution is centred on.
double centre(const ParameterSpec& p) {
  switch (p.distribution) {
    case Distribution::uniform: return 0.5 * (p.min + p.max);
    case Distribution::normal: return p.mean;
    case Distribution::log_normal: return p.median;
    case Distribution::log_uniform: return std::sqrt(p.min * p.max);
  }
  return 0.0;
}

/// Grid values checked up front, per parameter: every value of a list up to this long; of a longer
/// one (a fine range), its smallest, its largest and values evenly spread between. Each check
/// made a scene from its text (0.3 ms then, 20 us now that it patches the parsed scene): a range
/// of 10^6 steps took 5 min to check, and 23 s under ASan to reach a refused value 8000 steps in. Any value left unchecked that the scene refuses fails its
/// own runs, with the scene's message (README, "Studies").
constexpr std::size_t kCheckedGridValues = 200;

/// The grid values of a parameter that check_values_give_scenes builds scenes for.
std::vector<double> grid_probes(const std::vector<double>& values) {
  if (values.size() <= kCheckedGridValues) return values;
  std::vector<double> probes;
  probes.push_back(*std::min_element(values.begin(), values.end()));
  probes.push_back(*std::max_element(values.begin(), values.end()));
  for (std::size_t j = 0; j < kCheckedGridValues - 2; ++j)
    probes.push_back(values[j * (values.size() - 1) / (kCheckedGridValues - 3)]);
  return probes;
}

/// Refuses values that would make the base scene invalid, naming the parameter's line.
void check_values_give_scenes(const StudySpec& study, const ScenePatcher& base, const toml::array& tables,
                              const Source& src) {
  for (std::size_t i = 0; i < study.parameters.size(); ++i) {
    const ParameterSpec& p = study.parameters[i];
    std::vector<double> probes = grid_probes(p.values);
    if (study.design != DesignKind::grid) probes = {centre(p)};
    for (double v : probes) {
      try {
        base.scene(std::span(&p, 1), std::span(&v, 1), 0.0, 0.0, fmt::format("{} ({} = {})", study.scene_source, p.path, v));
      } catch (const SceneError& e) {
        fail(src, tables.get(i), fmt::format("parameter[{}]", i),
             fmt::format("{} = {} gives a scene that is refused: {}", p.path, v, e.what()));
      }
    }
  }
}

/// Reads the base scene named by `scene = "..."` (or the built-in insertion) and resolves it.
void read_base_scene(const toml::table& root, StudySpec& study, const Source& src) {
  const auto scene_path = text(root, "scene", "scene", src);
  BeamScene scene;
  if (scene_path) {
    std::filesystem::path p(*scene_path);
    if (p.is_relative() && !src.directory.empty()) p = src.directory / p;
    study.scene_source = std::filesystem::absolute(p).lexically_normal().string();
    try {
      scene = parse_scene_file(study.scene_source);
    } catch (const SceneError& e) {
      fail(src, root.get("scene"), "scene", fmt::format("the base scene is refused: {}", e.what()));
    }
  } else {
    study.scene_source = "<built-in insertion>";
    scene = parse_scene_text(default_insertion_toml(), study.scene_source);
  }
  if (!scene.has_insertion) {
    fail(src, root.get("scene"), "scene",
         fmt::format("the base scene {} has no [insertion] table: a study repeats insertions", study.scene_source));
  }
  if (const auto preset_name = text(root, "preset", "preset", src)) {
    // The study's resolution, over its base scene's: the scene's own keys are replaced.
    const ResolutionPreset* preset = find_resolution_preset(*preset_name);
    if (preset == nullptr)
      fail(src, root.get("preset"), "preset",
           fmt::format("unknown preset \"{}\": expected {}", *preset_name, resolution_preset_names()));
    apply_resolution_preset(scene, *preset);
  }
  study.base_scene_toml = to_toml(scene);
}

/// Reads the whole study from its parsed TOML.
StudySpec read_study(const toml::table& root, const Source& src) {
  check_keys(root, {"title", "scene", "preset", "seed", "design", "samples", "output", "repetitions", "parameter"}, "", src);
  StudySpec study;
  study.source_name = src.name;
  study.title = text(root, "title", "title", src).value_or("");
  read_base_scene(root, study, src);
  const ScenePatcher base(study.base_scene_toml, study.scene_source);

  if (const toml::node* seed = root.get("seed")) {
    const auto* i = seed->as_integer();
    if (i == nullptr || i->get() < 0) fail(src, seed, "seed", "expected a non-negative integer");
    study.seed = static_cast<std::uint64_t>(i->get());
  }
  const std::string design = text(root, "design", "design", src).value_or("grid");
  if (design == "grid") study.design = DesignKind::grid;
  else if (design == "monte_carlo") study.design = DesignKind::monte_carlo;
  else if (design == "latin_hypercube") study.design = DesignKind::latin_hypercube;
  else if (design == "sobol") study.design = DesignKind::sobol;
  else if (design == "saltelli") study.design = DesignKind::saltelli;
  else fail(src, root.get("design"), "design", fmt::format("unknown design '{}'; expected \"grid\", \"monte_carlo\", \"latin_hypercube\", \"sobol\" or \"saltelli\"", design));

  if (const toml::node* samples = root.get("samples")) {
    const auto* i = samples->as_integer();
    if (study.design == DesignKind::grid) fail(src, samples, "samples", "a grid has as many points as its values give; 'samples' is for random designs");
    if (i == nullptr || i->get() < 1 || i->get() > 100'000'000) fail(src, samples, "samples", "expected an integer from 1 to 10^8");
    study.samples = static_cast<int>(i->get());
  } else if (study.design != DesignKind::grid) {
    fail(src, nullptr, "samples", fmt::format("missing: a {} design needs the number of design points", design));
  }
  study.output = text(root, "output", "output", src).value_or("");
  if (!study.output.empty() && std::filesystem::path(study.output).is_relative() && !src.directory.empty()) {
    study.output = (src.directory / study.output).string();
  }

  if (const toml::node* node = root.get("repetitions")) {
    const auto* rep = node->as_table();
    if (rep == nullptr) fail(src, node, "repetitions", "expected a table");
    check_keys(*rep, {"count", "tool_tilt_sd_deg"}, "repetitions", src);
    if (const toml::node* count = rep->get("count")) {
      const auto* i = count->as_integer();
      if (i == nullptr || i->get() < 1 || i->get() > 1'000'000) fail(src, count, "repetitions.count", "expected an integer from 1 to 10^6");
      study.repetitions.count = static_cast<int>(i->get());
    }
    const double tilt = number(*rep, "tool_tilt_sd_deg", "repetitions.tool_tilt_sd_deg", src).value_or(0.0);
    if (tilt < 0.0 || tilt > 10.0) fail(src, rep->get("tool_tilt_sd_deg"), "repetitions.tool_tilt_sd_deg", fmt::format("must lie in [0, 10] deg, not {}", tilt));
    study.repetitions.tool_tilt_sd_deg = tilt;
  }

  const toml::array empty;
  const toml::array* tables = &empty;
  if (const toml::node* node = root.get("parameter")) {
    tables = node->as_array();
    if (tables == nullptr || !tables->is_array_of_tables()) fail(src, node, "parameter", "expected [[parameter]] tables");
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < tables->size(); ++i) {
    ParameterSpec p = read_parameter(*tables->get(i)->as_table(), i, study.design, base, study, src);
    if (!seen.insert(p.path).second) fail(src, tables->get(i), fmt::format("parameter[{}].path", i), fmt::format("'{}' is varied twice", p.path));
    study.parameters.push_back(std::move(p));
  }
  if (study.design != DesignKind::grid && study.parameters.empty()) {
    fail(src, nullptr, "parameter", fmt::format("a {} design needs at least one [[parameter]]", design));
  }
  if (study.design == DesignKind::grid) {
    std::size_t points = 1;
    for (const ParameterSpec& p : study.parameters) points *= p.values.size();
    if (points * static_cast<std::size_t>(study.repetitions.count) > 100'000'000) {
      fail(src, nullptr, "parameter", fmt::format("{} grid points x {} repetitions: more than 10^8 runs", points, study.repetitions.count));
    }
    study.samples = static_cast<int>(points);
  }
  if (study.design == DesignKind::saltelli) {
    // SALib's layout: per base sample A, AB_1..AB_D, BA_1..BA_D, B (first, total and second order).
    const std::size_t per_sample = 2 * study.parameters.size() + 2;
    if (static_cast<std::size_t>(study.samples) * per_sample > 100'000'000) {
      fail(src, root.get("samples"), "samples", fmt::format("{} base samples x (2 x {} + 2): more than 10^8 runs",
                                                            study.samples, study.parameters.size()));
    }
    if (study.repetitions.count != 1) {
      fail(src, root.get("repetitions"), "repetitions.count",
           "a saltelli design needs one run per design point (its estimators pair the rows); vary the tool's pose "
           "as parameters instead (insertion.angle_deg, insertion.azimuth_deg)");
    }
    study.base_samples = study.samples;
    study.samples = study.base_samples * static_cast<int>(per_sample);
  }
  check_values_give_scenes(study, base, *tables, src);
  return study;
}

/// Parses study text.
StudySpec parse_text(const std::string& text_in, const Source& src) {
  refuse_deep_toml_keys(text_in, src.name);  // before toml++ 3.3.0 can overflow its stack on one
  toml::table root;
  try {
    root = toml::parse(std::string_view(text_in), std::string_view(src.name));
  } catch (const toml::parse_error& e) {
    throw SceneError(src.name, static_cast<int>(e.source().begin.line), static_cast<int>(e.source().begin.column), "",
                     fmt::format("TOML syntax error: {}", e.description()));
  }
  return read_study(root, src);
}

}  // namespace

StudySpec parse_study_text(const std::string& text_in, const std::string& source_name) {
  return parse_text(text_in, Source{source_name, {}});
}

StudySpec parse_study_file(const std::string& path) {
  return parse_text(read_text_file(path, "study"), Source{path, std::filesystem::path(path).parent_path()});
}

std::string study_json(const StudySpec& study) {
  toml::table root;
  root.insert("title", study.title);
  root.insert("source", study.source_name);
  root.insert("scene_source", study.scene_source);
  root.insert("base_scene", study.base_scene_toml);
  // Seeds are 64-bit unsigned; TOML's integers are signed, so the seed is kept as text.
  root.insert("seed", std::to_string(study.seed));
  root.insert("design", design_name(study.design));
  root.insert("samples", study.samples);
  if (study.design == DesignKind::saltelli) root.insert("base_samples", study.base_samples);
  root.insert("repetitions", toml::table{{"count", study.repetitions.count},
                                         {"tool_tilt_sd_deg", study.repetitions.tool_tilt_sd_deg}});
  toml::array parameters;
  for (const ParameterSpec& p : study.parameters) {
    toml::table t{{"path", p.path}, {"integer", p.integer}};
    if (study.design == DesignKind::grid) {
      toml::array values;
      for (double v : p.values) values.push_back(v);
      t.insert("values", values);
    } else {
      t.insert("distribution", distribution_name(p.distribution));
      if (p.distribution == Distribution::uniform || p.distribution == Distribution::log_uniform)
        t.insert("min", p.min), t.insert("max", p.max);
      if (p.distribution == Distribution::normal) t.insert("mean", p.mean), t.insert("sd", p.sd);
      if (p.distribution == Distribution::log_normal) t.insert("median", p.median), t.insert("sigma", p.sigma);
    }
    parameters.push_back(t);
  }
  root.insert("parameters", parameters);
  std::ostringstream out;
  out << toml::json_formatter(root);
  return out.str();
}

}  // namespace cisim
