# Campaign plans from configuration, the runner, progress events, fault policy.
file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/procedures/*.cpp)
add_library(starbench_acquisition STATIC ${_sources})
add_library(starbench::acquisition ALIAS starbench_acquisition)
target_include_directories(starbench_acquisition PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# starbench::simulators only for the simulated sensor's parameters and presets, which the bench
# file describes (bench_config.h includes devices/sim/sensor_model.h): docs/architecture.md.
target_link_libraries(starbench_acquisition
  PUBLIC starbench::devices starbench::simulators starbench::db starbench::analysis
         tomlplusplus::tomlplusplus spdlog::spdlog nlohmann_json::nlohmann_json)
