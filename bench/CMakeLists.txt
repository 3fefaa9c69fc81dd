# The starbench program: command line and the wiring of configuration to concrete devices. The
# only target that links the drivers and the simulated instruments together.
file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_executable(starbench ${_sources})
target_include_directories(starbench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(starbench PRIVATE
  starbench::acquisition starbench::devices starbench::simulators starbench::db starbench::analysis
  CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt PkgConfig::PLPLOT)
target_compile_definitions(starbench PRIVATE STARBENCH_VERSION="${PROJECT_VERSION}")
install(TARGETS starbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
