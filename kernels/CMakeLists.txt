add_library(cisim_kernels
  beam_element.cpp
  block_tridiagonal.cpp
  block_tridiagonal_inverse.cpp
  block_tridiagonal_inertia.cpp
  dense_lu.cpp
  banded_lu.cpp
  closest_point_triangle.cpp
  shell_element.cpp
)
target_include_directories(cisim_kernels PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cisim_kernels PUBLIC Eigen3::Eigen xsimd)
