// Every host-side reply parser of the turntable protocol on one hostile line. Parsers must return
// a value or an error, never crash; an accepted position reply is finite.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "devices/turntable_codec.h"
#include "fuzz_support.h"

namespace tp = sb::devices::turntable_codec;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view reply(reinterpret_cast<const char*>(data), size);
  (void)sb::devices::ascii::parseOkReply(tp::kDialect, reply, "AX1:POS 1.00000");
  if (auto p = tp::parsePositionReply(reply, "AX1:POS?")) FUZZ_CHECK(std::isfinite(*p));
  if (auto r = tp::parseRateReply(reply, "AX1:RATE?")) FUZZ_CHECK(std::isfinite(*r));
  if (auto w = tp::parseWindowReply(reply, "AX1:WIN?")) FUZZ_CHECK(std::isfinite(*w));
  for (int decimals = 0; decimals <= 7; ++decimals) (void)tp::parseFixedReply(reply, decimals, "AX1:POS?");
  if (auto d = tp::parseDwellReply(reply, "AX1:DWEL?"))
    FUZZ_CHECK(*d >= 0 && *d <= sb::devices::turntable_icd::kMaxDwellMs);
  (void)tp::parseLimitsReply(reply, "AX1:LIM?");
  (void)tp::parseStatusReply(reply, "AX1:STAT?");
  (void)sb::devices::ascii::parseIdentityReply(tp::kDialect, reply);
  (void)sb::devices::ascii::parseErrorQueueReply(tp::kDialect, reply);
  return 0;
}
