find_package(GTest REQUIRED)
include(GoogleTest)

# The environment of the tests gtest_discover_tests found in `target`, one "VAR=value" argument
# per variable (a value may hold a ';'). Not through gtest_discover_tests' PROPERTIES: it flattens
# them into one list, so a second variable became a property name of its own and was never set.
# ctest includes this file after the discovered tests, so the tests exist when it runs.
function(starbench_test_environment target)
  set(_env "")
  math(EXPR _last "${ARGC} - 1")
  foreach(_i RANGE 1 ${_last})
    string(REPLACE ";" "\\;" _variable "${ARGV${_i}}")
    list(APPEND _env "${_variable}")
  endforeach()
  set(_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_environment.cmake")
  file(GENERATE OUTPUT "${_file}" CONTENT
"foreach(_test IN LISTS ${target}_TESTS)
  set_tests_properties(\"\${_test}\" PROPERTIES ENVIRONMENT [==[${_env}]==])
endforeach()
")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${_file}")
endfunction()

# One test executable per area; every *_test.cpp in the area's folder is part of it, so adding a
# test file needs no edit here.
function(starbench_test_area area)
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(NOT _tests)
    return()
  endif()
  add_executable(test_${area} ${_tests})
  target_include_directories(test_${area} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${area} PRIVATE starbench_test_support ${ARGN} GTest::gtest GTest::gmock GTest::gtest_main)
  # The archive's tests need the throw-away PostgreSQL server of the fixture archive_pg (below).
  if(area STREQUAL "archive")
    gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED archive_pg)
  else()
    gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
  # Under the sanitizers: what PLplot's cairo text stack leaks at exit is suppressed by library
  # name (tests/sanitize/lsan.supp); the program the end-to-end tests start inherits it.
  set(_sanitize_env "")
  if(STARBENCH_SANITIZE)
    set(_sanitize_env "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitize/lsan.supp:print_suppressions=0")
  endif()
  # Only the program's own end-to-end tests need the starbench executable (and so depend on it).
  if(area STREQUAL "archive")
    starbench_test_environment(test_${area} "STARBENCH_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                               "STARBENCH_EXE=$<TARGET_FILE:starbench>"
                               "STARBENCH_PG_DIR=${CMAKE_CURRENT_BINARY_DIR}/archive-pg" ${_sanitize_env})
  elseif(area STREQUAL "bench")
    starbench_test_environment(test_${area} "STARBENCH_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                               "STARBENCH_EXE=$<TARGET_FILE:starbench>" ${_sanitize_env})
  else()
    starbench_test_environment(test_${area} "STARBENCH_SOURCE_DIR=${PROJECT_SOURCE_DIR}" ${_sanitize_env})
  endif()
endfunction()

file(GLOB _support CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(starbench_test_support STATIC ${_support} ${CMAKE_CURRENT_SOURCE_DIR}/support/empty.cpp)
target_include_directories(starbench_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(starbench_test_support PUBLIC starbench::analysis GTest::gtest nlohmann_json::nlohmann_json)

starbench_test_area(analysis starbench::analysis)
starbench_test_area(devices starbench::devices starbench::simulators)
starbench_test_area(db starbench::db)
starbench_test_area(acquisition starbench::acquisition starbench::simulators)
starbench_test_area(bench starbench::acquisition starbench::app nlohmann_json::nlohmann_json)
# The archive's tests run against a throw-away PostgreSQL server that ctest starts before them
# and stops after them (the fixture archive_pg, tests/archive/pg_server.sh); run by itself, the
# test program starts one of its own.
starbench_test_area(archive starbench::db starbench::acquisition starbench::simulators PkgConfig::LIBPQ SQLite::SQLite3
                    nlohmann_json::nlohmann_json)
if(TARGET test_archive)
  target_sources(test_archive PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench/program_test_support.cpp)
  add_dependencies(test_archive starbench)
  set(_pg_dir ${CMAKE_CURRENT_BINARY_DIR}/archive-pg)  # as in starbench_test_area
  add_test(NAME archive.server.start COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/archive/pg_server.sh start ${_pg_dir})
  add_test(NAME archive.server.stop COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/archive/pg_server.sh stop ${_pg_dir})
  set_tests_properties(archive.server.start PROPERTIES FIXTURES_SETUP archive_pg)
  set_tests_properties(archive.server.stop PROPERTIES FIXTURES_CLEANUP archive_pg)
endif()
if(TARGET test_bench)
  add_dependencies(test_bench starbench)
endif()

# Seed studies of the simulated lab sensor: statistical, seconds to minutes, so not part of the
# test suite run (nor of the sanitizer build): built here, run by hand (docs/simulated-sensor.md).
if(NOT STARBENCH_SANITIZE)
  add_executable(study_lab_sensor_direct ${CMAKE_CURRENT_SOURCE_DIR}/studies/lab_sensor_direct.cpp)
  target_include_directories(study_lab_sensor_direct PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(study_lab_sensor_direct PRIVATE starbench::simulators)
endif()
if(NOT STARBENCH_SANITIZE)
  add_executable(study_lab_sensor_campaign ${CMAKE_CURRENT_SOURCE_DIR}/studies/lab_sensor_campaign.cpp
                                           ${CMAKE_CURRENT_SOURCE_DIR}/bench/program_test_support.cpp)
  target_include_directories(study_lab_sensor_campaign PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(study_lab_sensor_campaign PRIVATE starbench::acquisition starbench::simulators GTest::gtest)
  add_dependencies(study_lab_sensor_campaign starbench)
endif()

# The install rules: installs this build into a temporary prefix and runs the installed program
# from outside the source and build trees on an installed example campaign.
add_test(NAME install.InstalledProgramRunsAnInstalledCampaign
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR})
set_tests_properties(install.InstalledProgramRunsAnInstalledCampaign PROPERTIES TIMEOUT 300)
