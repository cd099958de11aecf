add_library(cisim_engine
  scene/scene_toml.cpp
  scene/scene_toml_write.cpp
  scene/scene_checks.cpp
  scene/scene_paths.cpp
  scene/scene_keys.cpp
  scene/scene_fields.cpp
  scene/scene_units.cpp
  scene/default_scene.cpp
  scene/scene_presets.cpp
  scene/toml_guard.cpp
  beam/beam_model.cpp
  beam/beam_workspace.cpp
  beam/guide_tube.cpp
  beam/inertia.cpp
  beam/static_solver.cpp
  beam/solve_failure.cpp
  contact/collision_points.cpp
  contact/contact_active_set.cpp
  contact/contact_memory.cpp
  contact/contact_delassus.cpp
  contact/contact_newton.cpp
  contact/contact_record.cpp
  contact/contact_squeeze.cpp
  contact/contact_stability.cpp
  contact/energy_ledger.cpp
  contact/contact_static_solver.cpp
  contact/load_stepping.cpp
  contact/plausibility.cpp
  contact/coulomb_newton.cpp
  contact/coulomb_newton_banded.cpp
  contact/coulomb_pgs.cpp
  contact/coulomb_polish.cpp
  contact/coulomb_residual.cpp
  insertion/insertion.cpp
  insertion/insertion_measures.cpp
  insertion/outcome_rules.cpp
  insertion/scene_geometry.cpp
  membrane/membrane_model.cpp
  membrane/membrane_geometry.cpp
  membrane/membrane_state.cpp
  geometry/cochlea.cpp
  geometry/mesh_io.cpp
  geometry/parametric_cochlea.cpp
  geometry/surface_index.cpp
)
target_include_directories(cisim_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cisim_engine PUBLIC cisim_kernels Eigen3::Eigen tomlplusplus::tomlplusplus
                                          spdlog::spdlog fmt::fmt)
# Embree and assimp stay private: no header of ours exposes their types.
target_link_libraries(cisim_engine PRIVATE embree assimp::assimp TBB::tbb)
