# Pure numerics: Eigen, Boost.Random's header-only normal deviate and the standard library (no
# I/O, no logging, no SQLite).
file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(starbench_analysis STATIC ${_sources})
add_library(starbench::analysis ALIAS starbench_analysis)
target_include_directories(starbench_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(starbench_analysis PUBLIC Eigen3::Eigen tl::expected PRIVATE Boost::headers)
