# Two targets, so that the host side never carries simulator code:
#  - starbench_devices: device interfaces, pure codecs, transports, drivers (src/).
#  - starbench_simulators: the simulated instruments and the device-side endpoints they are served
#    on (sim/: PtyEndpoint, TcpListener, InstrumentServer ...). They run the drivers' codecs, so
#    they link starbench_devices; nothing in src/ may include a devices/sim/ header.
# Both share one include tree (include/devices/, the simulators' headers under include/devices/sim/).
file(GLOB _device_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(starbench_devices STATIC ${_device_sources})
add_library(starbench::devices ALIAS starbench_devices)
target_include_directories(starbench_devices PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(starbench_devices
  PUBLIC starbench::analysis Boost::headers spdlog::spdlog fmt::fmt Threads::Threads
  PRIVATE PkgConfig::SERIALPORT)

file(GLOB _simulator_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_library(starbench_simulators STATIC ${_simulator_sources})
add_library(starbench::simulators ALIAS starbench_simulators)
target_link_libraries(starbench_simulators PUBLIC starbench::devices PRIVATE util)
