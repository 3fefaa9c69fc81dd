find_package(benchmark REQUIRED)
# One benchmark executable per library area: benchmarks/<area>_*.cpp.
foreach(area analysis devices db acquisition)
  file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}_*.cpp)
  if(_benches)
    add_executable(bench_${area} ${_benches})
    target_link_libraries(bench_${area} PRIVATE bench::${area} benchmark::benchmark benchmark::benchmark_main)
  endif()
endforeach()
