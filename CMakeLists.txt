cmake_minimum_required(VERSION 3.25)
project(starbench VERSION 0.2.0 LANGUAGES CXX)

# One library target per top-level folder (devices/ has two: the drivers and the simulated
# instruments); the dependency direction (analysis <- devices <- simulators; acquisition uses
# devices and db; bench uses all) is enforced by what each target links. docs/architecture.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

# Off for a consumer's build (a new compiler's new warning must not break it); the project's own
# scripts (scripts/build.sh, scripts/fuzz.sh) and so CI turn it on.
option(STARBENCH_WERROR "Treat warnings as errors" OFF)
option(STARBENCH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(STARBENCH_BUILD_TESTS "Build the test suite" ON)
option(STARBENCH_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(STARBENCH_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; scripts/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion)
if(STARBENCH_WERROR)
  add_compile_options(-Werror)
endif()
if(STARBENCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(STARBENCH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "STARBENCH_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14")
  endif()
  # Every library gets the coverage instrumentation and the sanitizers; only the fuzz targets link
  # libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(tl-expected REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)

# Library sources are globbed per folder (see each folder's CMakeLists.txt) so that adding a file
# to a library needs no edit of a shared CMakeLists.txt.
add_subdirectory(analysis)
add_subdirectory(devices)
add_subdirectory(db)
add_subdirectory(acquisition)
add_subdirectory(bench)

# `cmake --install <build> --prefix P`: P/bin/starbench (its default bench is embedded, so it needs
# no file to run), the example bench and campaign files under P/share/starbench/configs/, and the
# documentation under P/share/doc/starbench/. tests/install checks the installed program runs.
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/starbench/configs)
file(GLOB _docs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES README.md ${_docs} DESTINATION ${CMAKE_INSTALL_DOCDIR})

if(STARBENCH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(STARBENCH_BUILD_BENCHMARKS)
  add_subdirectory(tests/benchmarks)
endif()
if(STARBENCH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
