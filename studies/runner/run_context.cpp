/// @file run_context.cpp
/// @brief One planned run: patch the scene, fetch (or build) its geometry, insert, record.

#include "studies/runner/run_context.hpp"

#include "engine/insertion/insertion.hpp"
#include "engine/insertion/scene_geometry.hpp"

#include <fmt/format.h>

#include <chrono>
#include <optional>

namespace cisim {

/// One cochlea, built once and shared read-only by every run that uses it.
struct CachedGeometry {
  std::optional<SceneGeometry> scene;  ///< empty when it could not be built
  std::string error;  ///< why it could not be built (then every run on it fails with this)
};

StudyRunContext::StudyRunContext(const StudySpec& study)
    : study_(study), patcher_(study.base_scene_toml, study.scene_source) {}

StudyRunContext::~StudyRunContext() = default;

std::shared_ptr<const CachedGeometry> StudyRunContext::geometry(const BeamScene& scene) {
  // Keyed by the text of the [cochlea] table, and of [membrane] when the scene has one (the
  // membrane's factor depends on its material).
  const std::string key =
      cochlea_to_toml(scene.cochlea) + (has_membrane(scene) ? membrane_to_toml(scene.membrane) : std::string());
  const std::lock_guard lock(mutex_);
  Slot& slot = geometries_[key];
  slot.last_use = ++uses_;
  if (!slot.geometry) {
    slot.geometry = std::make_shared<CachedGeometry>();
    ++built_;
    try {
      slot.geometry->scene.emplace(build_scene_geometry(scene));
    } catch (const GeometryError& e) {
      slot.geometry->error = fmt::format("the {} could not be built: {}",
                                         e.part() == GeometryPart::membrane ? "membrane" : "cochlea", e.what());
    }
    // Bounded: the least recently used goes (its runs keep their reference). Which one goes does
    // not change any result, only whether a later run rebuilds it.
    while (geometries_.size() > kGeometryCacheSize) {
      auto oldest = geometries_.begin();
      for (auto it = geometries_.begin(); it != geometries_.end(); ++it)
        if (it->second.last_use < oldest->second.last_use) oldest = it;
      geometries_.erase(oldest);
    }
  }
  return slot.geometry;
}

long long StudyRunContext::geometries_built() const {
  const std::lock_guard lock(mutex_);
  return built_;
}

std::size_t StudyRunContext::geometries_kept() const {
  const std::lock_guard lock(mutex_);
  return geometries_.size();
}

RunRecord StudyRunContext::run(const RunPlan& plan) {
  using Clock = std::chrono::steady_clock;
  auto start = Clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  try {
    const BeamScene scene = patcher_.scene(study_.parameters, plan.values, plan.tilt_deg, plan.tilt_direction_deg,
                                           fmt::format("{} run {}", study_.source_name, plan.run_id));
    const std::shared_ptr<const CachedGeometry> g = geometry(scene);
    if (!g->error.empty()) return failed_record(plan, g->error, seconds());
    start = Clock::now();  // the run's own time: not the shared geometry's build, which one run waits for
    const SceneGeometry& geometry = *g->scene;
    const InsertionResult result = run_insertion(scene, geometry.cochlea, geometry.wall, false, geometry.membrane.get());
    return make_record(plan, scene, result, seconds());
  } catch (const std::exception& e) {
    return failed_record(plan, fmt::format("the run threw: {}", e.what()), seconds());
  }
}

}  // namespace cisim
