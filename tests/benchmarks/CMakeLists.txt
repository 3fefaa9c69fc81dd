find_package(benchmark REQUIRED)
# One benchmark executable per library area, perf_<area>, from tests/benchmarks/<area>_*.cpp.
foreach(area analysis devices db acquisition)
  file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}_*.cpp)
  if(_benches)
    add_executable(perf_${area} ${_benches})
    target_link_libraries(perf_${area} PRIVATE starbench::${area} benchmark::benchmark benchmark::benchmark_main)
  endif()
endforeach()
# The devices and acquisition benchmarks drive the drivers against the simulated instruments.
foreach(_perf perf_devices perf_acquisition)
  if(TARGET ${_perf})
    target_link_libraries(${_perf} PRIVATE starbench::simulators)
  endif()
endforeach()
# Peak memory of reading a stored session (not a Google Benchmark: ru_maxrss needs a process per
# measurement).
add_executable(perf_acquisition_memory memory_session_records.cpp)
target_link_libraries(perf_acquisition_memory PRIVATE starbench::acquisition starbench::simulators)
