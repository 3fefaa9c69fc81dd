// The campaign file loader on a hostile buffer, validated against the embedded simulated bench:
// a campaign or one error with a message.

#include "acquisition/campaign_config.h"

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "acquisition/bench_config.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const sb::acq::BenchConfig bench = sb::acq::defaultBenchConfig();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto campaign = sb::acq::parseCampaignConfig(text, "fuzz.toml", bench);
  if (!campaign) FUZZ_CHECK(!campaign.error().message.empty());
  return 0;
}
