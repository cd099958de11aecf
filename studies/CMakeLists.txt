add_library(cisim_io
  io/h5_file.cpp
  io/static_output.cpp
  io/contact_output.cpp
  io/insertion_output.cpp
)
target_include_directories(cisim_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cisim_io PUBLIC cisim_engine hdf5::hdf5 fmt::fmt)

add_executable(cisim cli/main.cpp)
target_link_libraries(cisim PRIVATE cisim_io cisim_engine CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(cisim PRIVATE CISIM_VERSION="${PROJECT_VERSION}"
                                         CISIM_ISA_FLAGS="${CISIM_ISA_FLAGS}")
