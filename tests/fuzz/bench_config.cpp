// The bench file loader on a hostile buffer: a bench configuration or one error with a message.

#include "acquisition/bench_config.h"

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto bench = sb::acq::parseBenchConfig(text, "fuzz.toml");
  if (!bench) FUZZ_CHECK(!bench.error().message.empty());
  return 0;
}
