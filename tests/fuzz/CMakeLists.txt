# libFuzzer targets (issue 18), built by the `fuzz` preset: clang with ASan and UBSan on every
# translation unit (CMakePresets.json), libFuzzer's main linked into these executables only.
# Run: build/fuzz/tests/fuzz/fuzz_scene_toml tests/fuzz/corpus/scene -runs=1000000
foreach(target fuzz_scene_toml fuzz_study_toml fuzz_mesh_load fuzz_journal)
  add_executable(${target} ${target}.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_scene_toml PRIVATE cisim_engine)
target_link_libraries(fuzz_study_toml PRIVATE cisim_studies cisim_engine)
target_link_libraries(fuzz_mesh_load PRIVATE cisim_engine)
target_link_libraries(fuzz_journal PRIVATE cisim_studies cisim_engine)
