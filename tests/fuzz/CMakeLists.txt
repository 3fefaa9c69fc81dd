# libFuzzer targets: one executable per tests/fuzz/<target>.cpp, each defining
# LLVMFuzzerTestOneInput. Built only with STARBENCH_FUZZ=ON (clang); `fuzz` builds them all and
# nothing else. Seeds: tests/fuzz/corpus/<target>/. Run by scripts/fuzz.sh.
file(GLOB _targets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_custom_target(fuzz)
foreach(_source ${_targets})
  get_filename_component(_name ${_source} NAME_WE)
  add_executable(fuzz_${_name} ${_source})
  target_link_libraries(fuzz_${_name} PRIVATE starbench::acquisition starbench::simulators starbench::devices starbench::db starbench::analysis)
  target_link_options(fuzz_${_name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${_name} PROPERTIES OUTPUT_NAME ${_name})
  add_dependencies(fuzz fuzz_${_name})
endforeach()
