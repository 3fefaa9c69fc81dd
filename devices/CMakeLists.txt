# Device interfaces, pure codecs, transports, drivers (src/) and simulated instruments (sim/).
file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_library(starbench_devices STATIC ${_sources})
add_library(bench::devices ALIAS starbench_devices)
target_include_directories(starbench_devices PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(starbench_devices
  PUBLIC bench::analysis Boost::headers spdlog::spdlog fmt::fmt Threads::Threads
  PRIVATE PkgConfig::SERIALPORT util)
