add_library(cisim_io
  io/h5_file.cpp
  io/static_output.cpp
  io/contact_output.cpp
  io/insertion_output.cpp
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

# The commit the build was configured from, stored with every study.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE CISIM_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT CISIM_GIT_COMMIT)
  set(CISIM_GIT_COMMIT "unknown")
endif()

add_executable(cisim cli/main.cpp)
target_link_libraries(cisim PRIVATE cisim_studies cisim_io cisim_engine CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(cisim PRIVATE CISIM_VERSION="${PROJECT_VERSION}"
                                         CISIM_ISA_FLAGS="${CISIM_ISA_FLAGS}"
                                         CISIM_GIT_COMMIT="${CISIM_GIT_COMMIT}")
