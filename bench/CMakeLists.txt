# The starbench program: command line and the wiring of configuration to concrete devices.
file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_executable(starbench ${_sources})
target_include_directories(starbench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(starbench PRIVATE
  bench::acquisition bench::devices bench::db bench::analysis
  CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt PkgConfig::PLPLOT)
target_compile_definitions(starbench PRIVATE STARBENCH_VERSION="${PROJECT_VERSION}")
