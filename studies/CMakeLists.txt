add_library(cisim_io
  io/h5_file.cpp
  io/static_output.cpp
  io/contact_output.cpp
  io/insertion_output.cpp
  io/paraview_frames.cpp
)
target_include_directories(cisim_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cisim_io PUBLIC cisim_engine hdf5::hdf5 fmt::fmt)

# Sensitivity studies: designs, the parallel runner and its journal, statistics, the study file.
add_library(cisim_studies
  design/study_toml.cpp
  design/scene_patch.cpp
  design/design.cpp
  runner/run_record.cpp
  runner/journal.cpp
  runner/study_runner.cpp
  stats/statistics.cpp
  io/study_output.cpp
)
target_include_directories(cisim_studies PUBLIC ${PROJECT_SOURCE_DIR} ${PCG_INCLUDE_DIR})
target_link_libraries(cisim_studies PUBLIC cisim_io cisim_engine TBB::tbb Boost::headers
                                    tomlplusplus::tomlplusplus spdlog::spdlog fmt::fmt)

# The commit of the source tree, looked up at every build (not only at configure time) and
# stored with every study.
set(CISIM_GIT_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/git_commit.hpp)
add_custom_target(cisim_git_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CISIM_GIT_HEADER} -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${CISIM_GIT_HEADER}
  COMMENT "Looking up the git commit")

add_executable(cisim cli/main.cpp)
add_dependencies(cisim cisim_git_commit)
target_include_directories(cisim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(cisim PRIVATE cisim_studies cisim_io cisim_engine CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(cisim PRIVATE CISIM_VERSION="${PROJECT_VERSION}"
                                         CISIM_ISA_FLAGS="${CISIM_ISA_FLAGS}")
