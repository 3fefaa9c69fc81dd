find_package(GTest REQUIRED)
include(GoogleTest)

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
  # Only the program's own end-to-end tests need the starbench executable (and so depend on it).
  set(_env "STARBENCH_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(area STREQUAL "bench")
    set(_env "STARBENCH_EXE=$<TARGET_FILE:starbench>;${_env}")
  endif()
  gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "${_env}")
endfunction()

file(GLOB _support CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(starbench_test_support STATIC ${_support} ${CMAKE_CURRENT_SOURCE_DIR}/support/empty.cpp)
target_include_directories(starbench_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(starbench_test_support PUBLIC bench::analysis GTest::gtest)

starbench_test_area(analysis bench::analysis)
starbench_test_area(devices bench::devices)
starbench_test_area(db bench::db)
starbench_test_area(acquisition bench::acquisition)
starbench_test_area(bench bench::acquisition nlohmann_json::nlohmann_json)
if(TARGET test_bench)
  add_dependencies(test_bench starbench)
endif()

# Seed studies of the simulated lab sensor: statistical, seconds to minutes, so not part of the
# test suite run (nor of the sanitizer build): built here, run by hand (docs/simulated-sensor.md).
if(NOT STARBENCH_SANITIZE)
  add_executable(study_lab_sensor_direct ${CMAKE_CURRENT_SOURCE_DIR}/studies/lab_sensor_direct.cpp)
  target_include_directories(study_lab_sensor_direct PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(study_lab_sensor_direct PRIVATE bench::devices)
endif()
if(NOT STARBENCH_SANITIZE)
  add_executable(study_lab_sensor_campaign ${CMAKE_CURRENT_SOURCE_DIR}/studies/lab_sensor_campaign.cpp
                                           ${CMAKE_CURRENT_SOURCE_DIR}/bench/program_test_support.cpp)
  target_include_directories(study_lab_sensor_campaign PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(study_lab_sensor_campaign PRIVATE bench::acquisition GTest::gtest)
  add_dependencies(study_lab_sensor_campaign starbench)
endif()
