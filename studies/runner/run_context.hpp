#pragma once
/// @file run_context.hpp
/// @brief What one process needs to run any planned insertion of a study: the scene patcher and
/// the cochleae built so far (one shared, read-only geometry per distinct cochlea). Shared by the
/// process's threads; the same in every MPI rank, so a run gives the same record wherever it runs.

#include "studies/design/design.hpp"
#include "studies/design/scene_patch.hpp"
#include "studies/design/study.hpp"
#include "studies/runner/run_record.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace cisim {

struct CachedGeometry;

/// The most geometries a context keeps built (least recently used first out; a run still using
/// an evicted one keeps it until it ends). A study over a parameter of the cochlea or of the
/// membrane builds one per run: kept all, a 1024-run stress map on the CT cochlea ran Embree out
/// of devices after about 270 ("cannot create the Embree device" for each later run).
inline constexpr std::size_t kGeometryCacheSize = 8;

/// Runs planned insertions of one study; thread-safe.
class StudyRunContext {
 public:
  /// Keeps a reference to `study`, which must outlive the context.
  explicit StudyRunContext(const StudySpec& study);
  ~StudyRunContext();
  StudyRunContext(const StudyRunContext&) = delete;
  StudyRunContext& operator=(const StudyRunContext&) = delete;

  /// Runs one planned insertion; never throws (a refused scene or a throw is a failed record).
  RunRecord run(const RunPlan& plan);

  /// Geometries built so far, and how many are kept now (at most kGeometryCacheSize).
  long long geometries_built() const;
  std::size_t geometries_kept() const;

 private:
  /// The geometry of `scene`'s cochlea (and membrane), built on first use.
  std::shared_ptr<const CachedGeometry> geometry(const BeamScene& scene);

  const StudySpec& study_;
  ScenePatcher patcher_;
  struct Slot {
    std::shared_ptr<CachedGeometry> geometry;
    std::uint64_t last_use = 0;
  };
  mutable std::mutex mutex_;  // builds are rare (one per distinct cochlea)
  std::map<std::string, Slot> geometries_;
  std::uint64_t uses_ = 0;
  long long built_ = 0;
};

}  // namespace cisim
