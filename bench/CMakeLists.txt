# The starbench program: command line and the wiring of configuration to concrete devices. The
# only target that links the drivers and the simulated instruments together.
# Everything but main() is a library, so that tests can call the program's parts directly (the
# web server's request handler, tests/bench/serve_*_test.cpp).
file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM _sources ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
add_library(starbench_app STATIC ${_sources})
add_library(starbench::app ALIAS starbench_app)
target_include_directories(starbench_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(starbench_app PUBLIC
  starbench::acquisition starbench::devices starbench::simulators starbench::db starbench::analysis
  CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt PkgConfig::PLPLOT)
target_compile_definitions(starbench_app PRIVATE STARBENCH_VERSION="${PROJECT_VERSION}")

add_executable(starbench ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
target_link_libraries(starbench PRIVATE starbench::app)
target_compile_definitions(starbench PRIVATE STARBENCH_VERSION="${PROJECT_VERSION}")
install(TARGETS starbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
