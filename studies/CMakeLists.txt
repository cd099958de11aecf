add_library(cisim_io
  io/h5_file.cpp
  io/static_output.cpp
  io/contact_output.cpp
  io/insertion_output.cpp
  io/run_quantities.cpp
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
  runner/run_context.cpp
  runner/study_runner.cpp
  runner/study_merge.cpp
  stats/statistics.cpp
  io/study_output.cpp
  io/study_input.cpp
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

# The command line, built with MPI when asked (CISIM_MPI); `cisim_without_mpi` then checks that
# the default build's path still compiles and links.
function(cisim_cli target with_mpi)
  add_executable(${target} cli/main.cpp cli/scene_commands.cpp cli/study_commands.cpp)
  add_dependencies(${target} cisim_git_commit)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
  target_link_libraries(${target} PRIVATE cisim_studies cisim_io cisim_engine CLI11::CLI11 spdlog::spdlog)
  target_compile_definitions(${target} PRIVATE CISIM_VERSION="${PROJECT_VERSION}"
                                               CISIM_ISA_FLAGS="${CISIM_ISA_FLAGS}" CISIM_WITH_MPI=${with_mpi}
                                               CISIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(with_mpi)
    target_link_libraries(${target} PRIVATE cisim_mpi)
  endif()
endfunction()

if(CISIM_MPI)
  # A study on MPI ranks: rank 0 hands runs out and writes the file (serial HDF5).
  add_library(cisim_mpi runner/mpi_study.cpp)
  target_link_libraries(cisim_mpi PUBLIC cisim_studies MPI::MPI_C TBB::tbb spdlog::spdlog)
  # The C API from C++: without these, mpi.h pulls in the deprecated C++ bindings.
  target_compile_definitions(cisim_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  cisim_cli(cisim 1)
  cisim_cli(cisim_without_mpi 0)
else()
  cisim_cli(cisim 0)
endif()
