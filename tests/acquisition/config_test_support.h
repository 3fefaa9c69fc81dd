#pragma once
// Shared by the acquisition configuration tests: where the committed configs/ live.

#include <cstdlib>
#include <filesystem>

namespace sb::acq::testing {

// STARBENCH_SOURCE_DIR under ctest; otherwise this file's own location (tests/acquisition/..).
inline std::filesystem::path sourceDir() {
  if (const char* dir = std::getenv("STARBENCH_SOURCE_DIR"); dir && *dir) return dir;
  return std::filesystem::path(__FILE__).parent_path().parent_path().parent_path();
}

inline std::filesystem::path configsDir() {
  return sourceDir() / "configs";
}

}  // namespace sb::acq::testing
