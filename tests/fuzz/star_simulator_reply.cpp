// Every host-side reply parser of the star simulator protocol on one hostile line.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "devices/star_simulator_codec.h"
#include "fuzz_support.h"

namespace sp = sb::devices::star_simulator_codec;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view reply(reinterpret_cast<const char*>(data), size);
  (void)sb::devices::ascii::parseOkReply(sp::kDialect, reply, "MAG 4.00");
  if (auto m = sp::parseMagnitudeReply(reply)) FUZZ_CHECK(std::isfinite(*m) && *m >= -1.0 && *m <= 8.0);
  if (auto b = sp::parseBandReply(reply)) {
    FUZZ_CHECK(b->loNm >= sb::devices::star_simulator_icd::kMinBandNm && b->loNm < b->hiNm &&
               b->hiNm <= sb::devices::star_simulator_icd::kMaxBandNm);
  }
  (void)sp::parseLampReply(reply);
  (void)sp::parseStatusReply(reply);
  (void)sb::devices::ascii::parseIdentityReply(sp::kDialect, reply);
  (void)sb::devices::ascii::parseErrorQueueReply(sp::kDialect, reply);
  return 0;
}
