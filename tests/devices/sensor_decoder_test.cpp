// The streaming FrameDecoder against the ICD's receiver rules: hunt for sync, length bound before
// buffering, CRC, then length consistency; rejected candidates resume the hunt after their sync
// word; incomplete candidates expire after 100 ms or at end of stream. Frames are built here from
// the ICD with this file's own bitwise CRC, independent of the codec's encoder.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "devices/sensor_codec.h"

namespace sb::devices {
namespace {

namespace sc = sensor_codec;
using Bytes = std::vector<std::uint8_t>;
using std::chrono::milliseconds;

std::uint16_t bitwiseCrc(const Bytes& bytes, std::size_t from, std::size_t to) {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = from; i < to; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (bytes[i] << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = static_cast<std::uint16_t>((crc & 0x8000) ? ((crc << 1) ^ 0x1021) : (crc << 1));
    }
  }
  return crc;
}

// sync, type, length (as given, so tests can lie about it), payload, CRC over type..payload.
Bytes frameBytes(std::uint8_t type, const Bytes& payload,
                 std::optional<std::uint16_t> length = std::nullopt) {
  const std::uint16_t n = length.value_or(static_cast<std::uint16_t>(payload.size()));
  // Sized once, not a 5-byte vector grown by insert(): GCC 12 at -O3 warns a false -Warray-bounds
  // on that.
  Bytes out(5 + payload.size());
  out[0] = 0xEB;
  out[1] = 0x90;
  out[2] = type;
  out[3] = static_cast<std::uint8_t>(n & 0xFF);
  out[4] = static_cast<std::uint8_t>(n >> 8);
  std::copy(payload.begin(), payload.end(), out.begin() + 5);
  const std::uint16_t crc = bitwiseCrc(out, 2, out.size());
  out.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  out.push_back(static_cast<std::uint8_t>(crc >> 8));
  return out;
}

void putLe(Bytes& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>((value >> (8 * i)) & 0xFF));
}

Bytes healthPayload(std::uint64_t timeUs, std::int16_t tempCentiC = 2150, std::uint16_t status = 0,
                    std::uint32_t dropped = 0) {
  Bytes p;
  putLe(p, timeUs, 8);
  putLe(p, static_cast<std::uint16_t>(tempCentiC), 2);
  putLe(p, status, 2);
  putLe(p, dropped, 4);
  return p;
}

struct TestStar {
  std::int32_t xQ, yQ;
  std::uint32_t grey;
  std::uint16_t peak;
  std::uint8_t count, flags;
};

Bytes starListPayload(std::uint32_t counter, std::uint64_t midUs, std::uint32_t exposureUs,
                      const std::vector<TestStar>& stars,
                      std::optional<std::uint8_t> countByte = std::nullopt) {
  Bytes p;
  putLe(p, counter, 4);
  putLe(p, midUs, 8);
  putLe(p, exposureUs, 4);
  putLe(p, 0, 2);
  p.push_back(countByte.value_or(static_cast<std::uint8_t>(stars.size())));
  for (const TestStar& s : stars) {
    putLe(p, static_cast<std::uint32_t>(s.xQ), 4);
    putLe(p, static_cast<std::uint32_t>(s.yQ), 4);
    putLe(p, s.grey, 4);
    putLe(p, s.peak, 2);
    p.push_back(s.count);
    p.push_back(s.flags);
  }
  return p;
}

Bytes windowPayload(std::uint32_t counter, std::uint8_t w, std::uint8_t h, std::size_t pixels) {
  Bytes p;
  putLe(p, counter, 4);
  p.push_back(0);
  putLe(p, 100, 2);
  putLe(p, 200, 2);
  p.push_back(w);
  p.push_back(h);
  for (std::size_t i = 0; i < pixels; ++i) putLe(p, 1000 + i, 2);
  return p;
}

HealthFrame expectedHealth(std::uint64_t timeUs) {
  return HealthFrame{timeUs, 2150, 0, 0};
}

Bytes concat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::vector<SensorFrame> framesOf(const std::vector<ReceivedFrame>& received) {
  std::vector<SensorFrame> out;
  for (const ReceivedFrame& r : received) out.push_back(r.frame);
  return out;
}

// bytesReceived = accepted frame bytes + discarded + buffered.
void expectBytesAccountedFor(const sc::FrameDecoder& decoder, std::uint64_t acceptedBytes) {
  const LinkCounters& c = decoder.counters();
  EXPECT_EQ(c.bytesReceived, acceptedBytes + c.bytesDiscarded + decoder.bufferedBytes());
}

TEST(SensorDecoder, DecodesWholeFramesWithTheirArrivalTime) {
  const Bytes health = frameBytes(3, healthPayload(42));
  const Bytes list = frameBytes(1, starListPayload(7, 1000, 140000, {{65536 * 3, -65536, 99, 50, 4, 1}}));
  const Bytes window = frameBytes(2, windowPayload(7, 3, 2, 6));
  sc::FrameDecoder decoder;
  const auto out = decoder.feed(concat({health, list, window}), Nanos{5'000});
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(42));
  const auto& l = std::get<StarList>(out[1].frame);
  EXPECT_EQ(l.frameCounter, 7u);
  EXPECT_EQ(l.exposureMidUs, 1000u);
  EXPECT_EQ(l.exposureUs, 140000u);
  ASSERT_EQ(l.stars.size(), 1u);
  EXPECT_EQ(l.stars[0], (StarRecord{3.0, -1.0, 99, 50, 4, 1}));
  const auto& w = std::get<StarWindow>(out[2].frame);
  EXPECT_EQ(w, (StarWindow{7, 0, 100, 200, 3, 2, {1000, 1001, 1002, 1003, 1004, 1005}}));
  for (const auto& r : out) EXPECT_EQ(r.arrivedAt, Nanos{5'000});
  const LinkCounters& c = decoder.counters();
  EXPECT_EQ(c.framesAccepted, 3u);
  EXPECT_EQ(c.starLists, 1u);
  EXPECT_EQ(c.starWindows, 1u);
  EXPECT_EQ(c.healthFrames, 1u);
  EXPECT_EQ(c.bytesDiscarded, 0u);
  EXPECT_EQ(decoder.bufferedBytes(), 0u);
  expectBytesAccountedFor(decoder, health.size() + list.size() + window.size());
}

TEST(SensorDecoder, SkipsGarbageIncludingLoneSyncBytes) {
  const Bytes frame = frameBytes(3, healthPayload(1));
  const Bytes garbage{0x00, 0xEB, 0x00, 0x90, 0xEB, 0xEB, 0x12, 0x90, 0x90, 0xEB};
  sc::FrameDecoder decoder;
  // The garbage ends in 0xEB, and the frame begins with 0xEB 0x90: EB EB 90 must find the second.
  const auto out = decoder.feed(concat({garbage, frame, garbage}), Nanos{0});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(1));
  // The trailing 0xEB may begin a sync word and is held back; the rest was skipped.
  EXPECT_EQ(decoder.bufferedBytes(), 1u);
  EXPECT_EQ(decoder.counters().bytesDiscarded, 2 * garbage.size() - 1);
  // Garbage right after an intact frame is a loss of step (and one damaged frame, malformed).
  EXPECT_EQ(decoder.counters().resyncs, 1u);
  EXPECT_EQ(decoder.counters().malformed, 1u);
  decoder.finish();
  EXPECT_EQ(decoder.bufferedBytes(), 0u);
  EXPECT_EQ(decoder.counters().bytesDiscarded, 2 * garbage.size());
  EXPECT_EQ(decoder.counters().incompleteDropped, 0u);  // a lone 0xEB is no candidate
  expectBytesAccountedFor(decoder, frame.size());
}

TEST(SensorDecoder, SplitReadsAtEveryByteOffset) {
  const Bytes list = frameBytes(1, starListPayload(1, 2, 3, {{1, 2, 3, 4, 5, 6}, {-7, -8, 9, 10, 11, 0}}));
  const Bytes stream = concat({Bytes{0x55, 0xEB}, list, frameBytes(3, healthPayload(9)), Bytes{0x01}});
  std::vector<SensorFrame> reference = framesOf(sc::FrameDecoder().feed(stream, Nanos{0}));
  ASSERT_EQ(reference.size(), 2u);
  for (std::size_t split = 0; split <= stream.size(); ++split) {
    sc::FrameDecoder decoder;
    const auto first = decoder.feed(std::span(stream).first(split), Nanos{1'000});
    const auto second = decoder.feed(std::span(stream).subspan(split), Nanos{2'000});
    std::vector<ReceivedFrame> all = first;
    all.insert(all.end(), second.begin(), second.end());
    ASSERT_EQ(framesOf(all), reference) << "split at " << split;
    // A frame is stamped with the read that brought its last byte.
    const std::size_t listEnd = 2 + list.size();
    EXPECT_EQ(all[0].arrivedAt, Nanos{split >= listEnd ? 1'000 : 2'000}) << split;
    EXPECT_EQ(decoder.counters().bytesReceived, stream.size());
    // The last byte, right after a frame, waits for a second one to tell a damaged sync word.
    EXPECT_EQ(decoder.counters().bytesDiscarded + decoder.bufferedBytes(), 3u);
  }
  // And one byte per read.
  sc::FrameDecoder decoder;
  std::vector<ReceivedFrame> all;
  for (std::size_t i = 0; i < stream.size(); ++i) {
    decoder.feed(std::span(stream).subspan(i, 1), Nanos{static_cast<std::int64_t>(i)}, all);
  }
  EXPECT_EQ(framesOf(all), reference);
  EXPECT_EQ(all[1].arrivedAt, Nanos{static_cast<std::int64_t>(stream.size() - 2)});
}

TEST(SensorDecoder, BadCrcDropsTheCandidateAndResumesAfterItsSyncWord) {
  Bytes bad = frameBytes(3, healthPayload(1));
  bad.back() ^= 0x01;
  const Bytes good = frameBytes(3, healthPayload(2));
  Bytes badPayload = frameBytes(3, healthPayload(3));
  badPayload[10] ^= 0x40;
  sc::FrameDecoder decoder;
  const auto out = decoder.feed(concat({bad, good, badPayload, good}), Nanos{0});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(2));
  EXPECT_EQ(decoder.counters().crcErrors, 2u);
  EXPECT_EQ(decoder.counters().resyncs, 1u);  // the first bad frame came before the decoder was in step
  EXPECT_EQ(decoder.counters().framesAccepted, 2u);
  expectBytesAccountedFor(decoder, 2 * good.size());
}

TEST(SensorDecoder, AFrameHiddenBehindARejectedCandidateIsFound) {
  // A corrupted sync word inside garbage claims a payload that swallows a real frame; when its CRC
  // fails, the hunt resumes right after the false sync word and finds the real frame.
  const Bytes real = frameBytes(3, healthPayload(77));
  Bytes stream{0xEB, 0x90, 0x03, 0x20, 0x00};  // claims 32 bytes of payload
  stream.insert(stream.end(), real.begin(), real.end());
  stream.resize(stream.size() + 40, 0x00);
  sc::FrameDecoder decoder;
  const auto out = decoder.feed(stream, Nanos{0});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(77));
  EXPECT_EQ(decoder.counters().crcErrors, 1u);
}

TEST(SensorDecoder, CorruptedSyncAndLengthBytes) {
  const Bytes good = frameBytes(3, healthPayload(5));
  for (std::size_t pos : {0u, 1u, 3u, 4u}) {
    for (int flip : {0x01, 0x80, 0xFF}) {
      Bytes bad = frameBytes(3, healthPayload(4));
      bad[pos] ^= static_cast<std::uint8_t>(flip);
      sc::FrameDecoder decoder;
      std::vector<ReceivedFrame> out = decoder.feed(concat({bad, good, good}), Nanos{0});
      decoder.finish(out);
      ASSERT_EQ(out.size(), 2u) << pos << " " << int(flip);
      EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(5));
      EXPECT_EQ(std::get<HealthFrame>(out[1].frame), expectedHealth(5));
      const LinkCounters& c = decoder.counters();
      if (pos >= 3) {
        EXPECT_EQ(c.crcErrors + c.lengthOverBound + c.incompleteDropped, 1u) << pos << " " << int(flip);
      }
      EXPECT_EQ(c.framesAccepted, 2u);
      expectBytesAccountedFor(decoder, 2 * good.size());
    }
  }
}

TEST(SensorDecoder, LengthOverBoundIsRejectedBeforeAnyPayloadArrives) {
  sc::FrameDecoder decoder;
  const Bytes header{0xEB, 0x90, 0x01, 0x01, 0x04};  // N = 1025
  EXPECT_TRUE(decoder.feed(header, Nanos{0}).empty());
  EXPECT_EQ(decoder.counters().lengthOverBound, 1u);
  EXPECT_EQ(decoder.counters().resyncs, 0u);  // never in step yet: nothing lost
  EXPECT_EQ(decoder.bufferedBytes(), 0u);     // nothing waits for the 1025 bytes
  const Bytes good = frameBytes(3, healthPayload(6));
  const auto out = decoder.feed(good, Nanos{1});
  ASSERT_EQ(out.size(), 1u);
  const Bytes maxHeader{0xEB, 0x90, 0x07, 0xFF, 0xFF};
  decoder.feed(maxHeader, Nanos{2});
  EXPECT_EQ(decoder.counters().lengthOverBound, 2u);
}

TEST(SensorDecoder, UnknownTypesWithGoodCrcAreSkippedWholeUpToTheBound) {
  // Its payload holds a valid frame, which must not be decoded: the unknown frame is skipped whole.
  Bytes payload = frameBytes(3, healthPayload(8));
  payload.resize(1024, 0xEB);
  const Bytes unknown = frameBytes(0x7F, payload);
  const Bytes zeroLength = frameBytes(0x00, {});
  const Bytes good = frameBytes(3, healthPayload(9));
  sc::FrameDecoder decoder;
  const auto out = decoder.feed(concat({unknown, zeroLength, good}), Nanos{0});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(9));
  EXPECT_EQ(decoder.counters().unknownType, 2u);
  EXPECT_EQ(decoder.counters().lengthOverBound, 0u);
  EXPECT_EQ(decoder.counters().resyncs, 0u);
  EXPECT_EQ(decoder.counters().bytesDiscarded, unknown.size() + zeroLength.size());
}

TEST(SensorDecoder, LengthInconsistentWithContentsIsMalformedAndSkippedWhole) {
  const Bytes inner = frameBytes(3, healthPayload(10));  // hidden in each malformed payload
  const auto padded = [&](Bytes p, std::size_t size) {
    p.insert(p.end(), inner.begin(), inner.end());
    p.resize(std::max(size, p.size()), 0);
    p.resize(size);
    return p;
  };
  const std::vector<Bytes> malformed{
      // Star list: count byte 2 but one record.
      frameBytes(1, starListPayload(1, 0, 0, {{0, 0, 0, 0, 0, 0}}, 2)),
      // Star list: 19 + 16 K + 7 bytes.
      frameBytes(1, padded(starListPayload(1, 0, 0, {}), 19 + 7 + inner.size())),
      // Star list: 33 records, count byte 33.
      frameBytes(1, starListPayload(1, 0, 0, std::vector<TestStar>(33, TestStar{1, 1, 1, 1, 1, 1}))),
      // Star list shorter than its fixed part.
      frameBytes(1, Bytes(18, 0)),
      // Window: width 0, 16; length not 11 + 2 W H.
      frameBytes(2, padded(windowPayload(1, 0, 1, 0), 11 + inner.size())),
      frameBytes(2, windowPayload(1, 16, 1, 16)),
      frameBytes(2, windowPayload(1, 1, 16, 16)),
      frameBytes(2, padded(windowPayload(1, 2, 2, 4), 11 + 8 + inner.size())),
      frameBytes(2, Bytes(10, 1)),
      // Health: 15 and 17 + inner bytes.
      frameBytes(3, Bytes(15, 0)),
      frameBytes(3, padded(healthPayload(1), 16 + inner.size())),
  };
  const Bytes good = frameBytes(3, healthPayload(11));
  for (std::size_t i = 0; i < malformed.size(); ++i) {
    sc::FrameDecoder decoder;
    const auto out = decoder.feed(concat({malformed[i], good}), Nanos{0});
    ASSERT_EQ(out.size(), 1u) << "case " << i;
    EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(11)) << "case " << i;
    EXPECT_EQ(decoder.counters().malformed, 1u) << "case " << i;
    EXPECT_EQ(decoder.counters().crcErrors, 0u) << "case " << i;
    EXPECT_EQ(decoder.counters().bytesDiscarded, malformed[i].size()) << "case " << i;
  }
  // The boundaries are fine: 32 stars, 15 x 15 and 1 x 1 windows, an empty star list.
  sc::FrameDecoder decoder;
  const auto out = decoder.feed(
      concat({frameBytes(1, starListPayload(1, 0, 0, std::vector<TestStar>(32, TestStar{1, 1, 1, 1, 1, 1}))),
              frameBytes(2, windowPayload(1, 15, 15, 225)), frameBytes(2, windowPayload(1, 1, 1, 1)),
              frameBytes(1, starListPayload(1, 0, 0, {}))}),
      Nanos{0});
  EXPECT_EQ(out.size(), 4u);
  EXPECT_EQ(decoder.counters().malformed, 0u);
}

TEST(SensorDecoder, EndOfStreamDropsTheIncompleteCandidateAndRehuntsItsBytes) {
  const Bytes good = frameBytes(3, healthPayload(12));
  Bytes stream{0xEB, 0x90, 0x01, 0x00, 0x02};  // claims 512 bytes that never come
  stream.insert(stream.end(), good.begin(), good.end());
  const Bytes partial(good.begin(), good.begin() + 9);
  stream.insert(stream.end(), partial.begin(), partial.end());
  sc::FrameDecoder decoder;
  EXPECT_TRUE(decoder.feed(stream, Nanos{0}).empty());
  const auto out = decoder.finish();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(12));
  EXPECT_EQ(decoder.counters().incompleteDropped, 2u);  // the false one, then the cut-off one
  EXPECT_EQ(decoder.counters().resyncs, 1u);            // step lost once: after the intact frame
  EXPECT_EQ(decoder.bufferedBytes(), 0u);
  expectBytesAccountedFor(decoder, good.size());
}

TEST(SensorDecoder, CandidateStillIncomplete100msAfterItsSyncIsDropped) {
  const Bytes a = frameBytes(3, healthPayload(13));
  const Bytes b = frameBytes(3, healthPayload(14));
  {
    // The rest arrives 100 ms + 1 ns after the sync word: too late; the hunt resumes after the
    // sync word and finds the next frame in the late bytes.
    sc::FrameDecoder decoder;
    EXPECT_TRUE(decoder.feed(std::span(a).first(10), Nanos{0}).empty());
    const auto out = decoder.feed(concat({Bytes(a.begin() + 10, a.end()), b}), milliseconds(100) + Nanos{1});
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(14));
    EXPECT_EQ(decoder.counters().incompleteDropped, 1u);
  }
  {
    // Exactly 100 ms is still in time.
    sc::FrameDecoder decoder;
    decoder.feed(std::span(a).first(10), Nanos{0});
    const auto out = decoder.feed(std::span(a).subspan(10), milliseconds(100));
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(std::get<HealthFrame>(out[0].frame), expectedHealth(13));
    EXPECT_EQ(decoder.counters().incompleteDropped, 0u);
  }
  {
    // The age counts from the read that completed the sync word.
    sc::FrameDecoder decoder;
    decoder.feed(std::span(a).first(1), Nanos{0});
    decoder.feed(std::span(a).subspan(1, 5), milliseconds(50));
    EXPECT_TRUE(decoder.expire(milliseconds(150)).empty());
    EXPECT_EQ(decoder.counters().incompleteDropped, 0u);
    decoder.expire(milliseconds(150) + Nanos{1});
    EXPECT_EQ(decoder.counters().incompleteDropped, 1u);
    // Type, length and the first payload byte were hunted again and held no sync byte.
    EXPECT_EQ(decoder.bufferedBytes(), 0u);
    EXPECT_EQ(decoder.counters().bytesDiscarded, 6u);
  }
  {
    // An explicit expire() finds a complete frame behind an expired candidate.
    sc::FrameDecoder decoder;
    const Bytes stream = concat({Bytes{0xEB, 0x90, 0x03, 0x00, 0x01}, b});
    EXPECT_TRUE(decoder.feed(stream, Nanos{0}).empty());
    EXPECT_TRUE(decoder.expire(milliseconds(99)).empty());
    const auto out = decoder.expire(milliseconds(101));
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].arrivedAt, Nanos{0});  // it arrived with the first read
    EXPECT_EQ(decoder.counters().incompleteDropped, 1u);
  }
}

// ---- 10,000 random frames, 1 % corrupted ----

SensorFrame randomFrame(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> kind(0, 9);
  std::uniform_int_distribution<std::uint32_t> u32;
  std::uniform_int_distribution<int> byte(0, 255);
  const int k = kind(rng);
  if (k < 6) {
    StarList list;
    list.frameCounter = u32(rng);
    list.exposureMidUs = (static_cast<std::uint64_t>(u32(rng)) << 20) ^ u32(rng);
    list.exposureUs = u32(rng);
    list.status = static_cast<std::uint16_t>(u32(rng));
    const int stars = k == 0 ? std::uniform_int_distribution<int>(0, 32)(rng)
                             : std::uniform_int_distribution<int>(1, 3)(rng);
    for (int s = 0; s < stars; ++s) {
      list.stars.push_back(StarRecord{
          sc::fromQ16(static_cast<std::int32_t>(u32(rng))), sc::fromQ16(static_cast<std::int32_t>(u32(rng))),
          u32(rng), static_cast<std::uint16_t>(u32(rng)), static_cast<std::uint8_t>(byte(rng)),
          static_cast<std::uint8_t>(byte(rng))});
    }
    return list;
  }
  if (k < 8) {
    StarWindow window;
    window.frameCounter = u32(rng);
    window.starIndex = static_cast<std::uint8_t>(byte(rng));
    window.col0 = static_cast<std::uint16_t>(u32(rng));
    window.row0 = static_cast<std::uint16_t>(u32(rng));
    window.width = static_cast<std::uint8_t>(std::uniform_int_distribution<int>(1, 15)(rng));
    window.height = static_cast<std::uint8_t>(std::uniform_int_distribution<int>(1, 15)(rng));
    for (int i = 0; i < window.width * window.height; ++i)
      window.grey.push_back(static_cast<std::uint16_t>(u32(rng)));
    return window;
  }
  return HealthFrame{(static_cast<std::uint64_t>(u32(rng)) << 32) | u32(rng),
                     static_cast<std::int16_t>(u32(rng)), static_cast<std::uint16_t>(u32(rng)), u32(rng)};
}

TEST(SensorDecoder, TenThousandRandomFramesWithOnePercentCorrupted) {
  std::mt19937_64 rng(20261213);
  Bytes stream;
  std::vector<SensorFrame> intact;
  std::uint64_t intactBytes = 0;
  int corrupted = 0;
  for (int i = 0; i < 10'000; ++i) {
    const SensorFrame frame = randomFrame(rng);
    Bytes bytes = sc::encode(frame).value();
    if (std::uniform_int_distribution<int>(0, 99)(rng) == 0) {
      ++corrupted;
      // 1 to 3 flips at distinct positions; half of the first ones in the sync or length bytes.
      const int flips = std::uniform_int_distribution<int>(1, 3)(rng);
      std::vector<std::size_t> positions;
      while (static_cast<int>(positions.size()) < flips) {
        std::size_t pos = std::uniform_int_distribution<std::size_t>(0, bytes.size() - 1)(rng);
        if (positions.empty() && std::uniform_int_distribution<int>(0, 1)(rng) == 0) {
          pos = std::array<std::size_t, 4>{0, 1, 3, 4}[std::uniform_int_distribution<int>(0, 3)(rng)];
        }
        if (std::find(positions.begin(), positions.end(), pos) == positions.end()) positions.push_back(pos);
      }
      for (std::size_t pos : positions) {
        bytes[pos] ^= static_cast<std::uint8_t>(std::uniform_int_distribution<int>(1, 255)(rng));
      }
    } else {
      intact.push_back(frame);
      intactBytes += bytes.size();
    }
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  }
  ASSERT_GT(corrupted, 50);

  // Reads of random sizes, 1 us apart (far inside the 100 ms a candidate may wait).
  sc::FrameDecoder decoder;
  std::vector<ReceivedFrame> received;
  std::size_t offset = 0;
  std::int64_t t = 0;
  while (offset < stream.size()) {
    const std::size_t size =
        std::min(stream.size() - offset, std::uniform_int_distribution<std::size_t>(1, 3000)(rng));
    decoder.feed(std::span(stream).subspan(offset, size), Nanos{t += 1000}, received);
    offset += size;
  }
  decoder.finish(received);

  ASSERT_EQ(received.size(), intact.size());
  for (std::size_t i = 0; i < intact.size(); ++i) {
    ASSERT_EQ(received[i].frame, intact[i]) << "frame " << i;
  }
  const LinkCounters& c = decoder.counters();
  EXPECT_EQ(c.framesAccepted, intact.size());
  EXPECT_EQ(c.bytesReceived, stream.size());
  EXPECT_EQ(c.unknownType, 0u);  // needs a good CRC
  // Each corrupted frame is counted once (a damaged sync word as malformed).
  EXPECT_EQ(c.crcErrors + c.lengthOverBound + c.malformed + c.incompleteDropped,
            static_cast<std::uint64_t>(corrupted));
  expectBytesAccountedFor(decoder, intactBytes);
}

}  // namespace
}  // namespace sb::devices
