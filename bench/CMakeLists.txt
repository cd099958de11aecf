add_executable(cisim_bench
  kernels/bench_beam_element.cpp
  kernels/bench_block_tridiagonal.cpp
  kernels/bench_block_tridiagonal_inverse.cpp
  kernels/bench_dense_lu.cpp
  engine/bench_static_solve.cpp
  engine/bench_coulomb_pgs.cpp
  engine/bench_contact_step.cpp
  engine/bench_surface_index.cpp
  engine/bench_insertion.cpp
  engine/bench_membrane.cpp
  studies/bench_study.cpp
  studies/bench_scene_patch.cpp
)
target_include_directories(cisim_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(cisim_bench PRIVATE CISIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(cisim_bench PRIVATE cisim_studies cisim_engine cisim_kernels benchmark::benchmark_main TBB::tbb)
