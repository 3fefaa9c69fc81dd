# Campaign plans from configuration, the runner, progress events, fault policy.
file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/procedures/*.cpp)
add_library(starbench_acquisition STATIC ${_sources})
add_library(starbench::acquisition ALIAS starbench_acquisition)
target_include_directories(starbench_acquisition PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# No starbench::simulators: the simulated sensor's parameters the bench file describes are in
# devices proper (devices/sensor_sim_params.h); only the program links drivers and simulators.
target_link_libraries(starbench_acquisition
  PUBLIC starbench::devices starbench::db starbench::analysis
         tomlplusplus::tomlplusplus spdlog::spdlog nlohmann_json::nlohmann_json)
