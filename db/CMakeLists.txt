# The SQLite session store: schema, migrations, writer, readers, replay, export; the model file;
# the PostgreSQL archive (db/archive.h).
file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(starbench_db STATIC ${_sources})
add_library(starbench::db ALIAS starbench_db)
target_include_directories(starbench_db PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(starbench_db PUBLIC starbench::analysis fmt::fmt Threads::Threads PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json)
# libpq (Debian libpq-dev) for the PostgreSQL archive; docs/archive.md says why not libpqxx.
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET GLOBAL libpq)
target_link_libraries(starbench_db PRIVATE PkgConfig::LIBPQ)
