// The host's sensor frame decoder on hostile bytes: the stream is cut into reads of sizes taken
// from the input's first byte and arrives at times stepping by its second byte (ms), so splits and
// the incomplete-candidate timeout are exercised. Every accepted frame that the encoder can write
// must decode back to itself from the encoder's bytes; finish() leaves nothing buffered.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "devices/sensor_codec.h"
#include "fuzz_support.h"

namespace codec = sb::devices::sensor_codec;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::size_t chunk = 1 + data[0];
  const auto stepNs = static_cast<std::int64_t>(data[1]) * 1'000'000;
  const std::span<const std::uint8_t> stream(data + 2, size - 2);

  codec::FrameDecoder decoder;
  std::vector<sb::devices::ReceivedFrame> frames;
  sb::devices::Nanos now{0};
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    decoder.feed(stream.subspan(at, std::min(chunk, stream.size() - at)), now, frames);
    now += sb::devices::Nanos{stepNs};
  }
  decoder.finish(frames);
  FUZZ_CHECK(decoder.bufferedBytes() == 0);
  FUZZ_CHECK(decoder.counters().framesAccepted == frames.size());
  FUZZ_CHECK(decoder.counters().bytesReceived == stream.size());

  for (const auto& received : frames) {
    auto bytes = codec::encode(received.frame);
    if (!bytes) continue;  // e.g. a window side the encoder refuses but the decoder takes
    FUZZ_CHECK(bytes->size() >= codec::kHeaderBytes + codec::kCrcBytes);
    const std::span<const std::uint8_t> payload(bytes->data() + codec::kHeaderBytes,
                                                bytes->size() - codec::kHeaderBytes - codec::kCrcBytes);
    auto again = codec::decodePayload((*bytes)[2], payload);
    FUZZ_CHECK(again.has_value());
    FUZZ_CHECK(*again == received.frame);
  }
  return 0;
}
