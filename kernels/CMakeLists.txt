add_library(cisim_kernels
  beam_element.cpp
  block_tridiagonal.cpp
  closest_point_triangle.cpp
)
target_include_directories(cisim_kernels PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cisim_kernels PUBLIC Eigen3::Eigen xsimd)
