include(Catch)
# Tests read ../shared beside the clone; CI=true makes a missing file a failure.

# What every test executable needs: the libraries, and where the binary, ../shared and the sources are.
function(cisim_test_executable target)
  target_link_libraries(${target} PRIVATE cisim_studies cisim_io cisim_engine cisim_kernels Catch2::Catch2WithMain
                                            TBB::tbb)
  target_compile_definitions(${target} PRIVATE
    CISIM_EXE="$<TARGET_FILE:cisim>"
    CISIM_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    CISIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${target} cisim)
endfunction()

# The study runner's tests alone (the journal, the sweep and its threads, shards): what the
# ThreadSanitizer build runs (the tsan preset, README "Sanitizers").
if(CISIM_RUNNER_TESTS)
  add_executable(cisim_runner_tests studies/runner/test_journal.cpp studies/runner/test_sweep.cpp studies/runner/test_run_context.cpp
                                    studies/runner/test_study_merge.cpp)
  cisim_test_executable(cisim_runner_tests)
  catch_discover_tests(cisim_runner_tests EXTRA_ARGS --warn NoTests)
endif()
if(NOT CISIM_BUILD_TESTS)
  return()
endif()

add_executable(cisim_tests
  kernels/test_beam_element.cpp
  kernels/test_block_tridiagonal.cpp
  kernels/test_block_tridiagonal_inverse.cpp
  kernels/test_block_tridiagonal_inertia.cpp
  kernels/test_closest_point_triangle.cpp
  kernels/test_dense_lu.cpp
  kernels/test_banded_lu.cpp
  fuzz/test_fuzz_regressions.cpp
  kernels/test_shell_element.cpp
  engine/scene/test_scene_toml.cpp
  engine/scene/test_scene_units.cpp
  engine/scene/test_scene_keys.cpp
  engine/scene/test_scene_paths.cpp
  engine/scene/test_scene_checks.cpp
  engine/beam/test_static_solver.cpp
  engine/beam/test_beam_model.cpp
  engine/beam/test_inertia.cpp
  engine/contact/test_collision_points.cpp
  engine/contact/test_contact_memory.cpp
  engine/contact/test_plausibility.cpp
  engine/contact/test_contact_squeeze.cpp
  engine/contact/test_energy_ledger.cpp
  engine/contact/test_coulomb_pgs.cpp
  engine/contact/test_coulomb_newton_banded.cpp
  engine/contact/test_contact_static.cpp
  engine/contact/test_stability.cpp
  engine/contact/test_snap_off.cpp
  engine/geometry/test_mesh_io.cpp
  engine/geometry/test_parametric_cochlea.cpp
  engine/geometry/test_surface_index.cpp
  engine/insertion/test_insertion.cpp
  engine/insertion/test_insertion_pose.cpp
  studies/io/test_h5_file.cpp
  studies/io/test_paraview_frames.cpp
  studies/io/test_run_quantities.cpp
  studies/io/test_study_output.cpp
  validation/test_beam_validation.cpp
  validation/test_contact_validation.cpp
  validation/test_membrane_validation.cpp
  engine/membrane/test_membrane_contact.cpp
  engine/membrane/test_membrane_model.cpp
  studies/test_cli.cpp
  studies/test_sensitivity.cpp
  studies/design/test_design.cpp
  studies/design/test_study_toml.cpp
  studies/design/test_scene_patch.cpp
  studies/runner/test_journal.cpp
  studies/runner/test_sweep.cpp
  studies/runner/test_run_context.cpp
  studies/runner/test_study_merge.cpp
  studies/stats/test_statistics.cpp
)
cisim_test_executable(cisim_tests)
if(CISIM_MPI)
  # mpirun -np N cisim sweep; and the build without MPI, which must refuse it.
  target_sources(cisim_tests PRIVATE studies/runner/test_mpi_study.cpp)
  target_compile_definitions(cisim_tests PRIVATE CISIM_MPIEXEC="${MPIEXEC_EXECUTABLE}"
                                                 CISIM_EXE_WITHOUT_MPI="$<TARGET_FILE:cisim_without_mpi>")
  add_dependencies(cisim_tests cisim_without_mpi)
endif()
# --warn NoTests: a name that matches no test (ctest splits names at ";") fails instead of passing empty.
catch_discover_tests(cisim_tests EXTRA_ARGS --warn NoTests)
# The longest test (the built-in study's slice: 275-421 s in CI, two threads) first: ctest -j runs
# tests in descending COST, and a fresh clone has no cost data, so without it the slice started
# among the last and the suite took its whole length after the rest (531 s in CI at 2494501).
# Set after discovery: this file is included after catch_discover_tests' own.
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/test_costs.cmake"
     "set_tests_properties(\"every run of the built-in study ends by a physical rule, none failed\" PROPERTIES COST 1000)\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${CMAKE_CURRENT_BINARY_DIR}/test_costs.cmake")
