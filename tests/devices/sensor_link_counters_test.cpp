// Every damaged frame lands in exactly one of the decoder's counters: a stream of known frames,
// a known number of them damaged in known ways, each damaged one between intact ones, and the
// counters' sums checked exactly; resyncs count losses of step, not frames.

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "devices/sensor_codec.h"

namespace sb::devices {
namespace {

namespace sc = sensor_codec;
using Bytes = std::vector<std::uint8_t>;

std::uint16_t crcOf(const Bytes& frame) {
  // CRC-16/CCITT-FALSE over type, length and payload, written here from the ICD.
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 2; i + 2 < frame.size(); ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (frame[i] << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = static_cast<std::uint16_t>((crc & 0x8000) ? ((crc << 1) ^ 0x1021) : (crc << 1));
    }
  }
  return crc;
}

void resign(Bytes& frame) {
  const std::uint16_t crc = crcOf(frame);
  frame[frame.size() - 2] = static_cast<std::uint8_t>(crc & 0xFF);
  frame[frame.size() - 1] = static_cast<std::uint8_t>(crc >> 8);
}

Bytes starList(std::uint32_t counter, int stars) {
  StarList list;
  list.frameCounter = counter;
  list.exposureMidUs = 1000ull * counter;
  list.exposureUs = 20000;
  for (int i = 0; i < stars; ++i) {
    list.stars.push_back(StarRecord{100.25 + i, 200.5 + counter % 7, 5000u + counter, 900, 9, 0});
  }
  auto bytes = sc::encode(list);
  EXPECT_TRUE(bytes) << bytes.error().message;
  return *bytes;
}

Bytes health(std::uint32_t counter) {
  HealthFrame h;
  h.sensorTimeUs = 1'000'000ull * counter;
  h.temperatureCentiC = 2150;
  auto bytes = sc::encode(h);
  EXPECT_TRUE(bytes) << bytes.error().message;
  return *bytes;
}

std::uint64_t damagedTotal(const LinkCounters& c) {
  return c.crcErrors + c.lengthOverBound + c.malformed + c.unknownType + c.incompleteDropped;
}

enum class Damage {
  PayloadBit,    // crcErrors
  CrcBit,        // crcErrors
  OverBound,     // lengthOverBound
  UnknownType,   // unknownType (re-signed)
  BadTypeBit,    // crcErrors (type flipped, not re-signed)
  Inconsistent,  // malformed (star list whose star count disagrees with N, re-signed)
  SyncByte0,     // malformed (intact contents behind a damaged first sync byte)
  SyncByte1,     // crcErrors (damaged second sync byte and a payload bit)
  BothSync,      // malformed (neither sync byte)
  Truncated,     // crcErrors (cut short; the next frame's bytes complete it wrongly)
};

Bytes damage(Bytes frame, Damage how) {
  switch (how) {
    case Damage::PayloadBit:
      frame[9] ^= 0x10;
      break;
    case Damage::CrcBit:
      frame.back() ^= 0x01;
      break;
    case Damage::OverBound:
      frame[3] = 0x01;
      frame[4] = 0x04;  // N = 1025
      break;
    case Damage::UnknownType:
      frame[2] = 0x7A;
      resign(frame);
      break;
    case Damage::BadTypeBit:
      frame[2] ^= 0x04;
      break;
    case Damage::Inconsistent:
      frame[5 + 18] = static_cast<std::uint8_t>(frame[5 + 18] + 1);  // star count byte
      resign(frame);
      break;
    case Damage::SyncByte0:
      frame[0] = 0x6B;
      break;
    case Damage::SyncByte1:
      frame[1] = 0x91;
      frame[8] ^= 0x02;
      break;
    case Damage::BothSync:
      frame[0] = 0x00;
      frame[1] = 0x00;
      break;
    case Damage::Truncated:
      frame.resize(frame.size() - 6);
      break;
  }
  return frame;
}

TEST(SensorLinkCounters, EachKnownDamageLandsInItsOneCounter) {
  struct Case {
    Damage how;
    std::uint64_t LinkCounters::*counter;
  };
  const std::vector<Case> cases{
      {Damage::PayloadBit, &LinkCounters::crcErrors},      {Damage::CrcBit, &LinkCounters::crcErrors},
      {Damage::OverBound, &LinkCounters::lengthOverBound}, {Damage::UnknownType, &LinkCounters::unknownType},
      {Damage::BadTypeBit, &LinkCounters::crcErrors},      {Damage::Inconsistent, &LinkCounters::malformed},
      {Damage::SyncByte0, &LinkCounters::malformed},       {Damage::SyncByte1, &LinkCounters::crcErrors},
      {Damage::BothSync, &LinkCounters::malformed},        {Damage::Truncated, &LinkCounters::crcErrors},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    sc::FrameDecoder decoder;
    Bytes stream = starList(1, 2);
    const Bytes bad = damage(starList(2, 3), cases[i].how);
    stream.insert(stream.end(), bad.begin(), bad.end());
    for (std::uint32_t k = 3; k < 6; ++k) {
      const Bytes good = starList(k, 1);
      stream.insert(stream.end(), good.begin(), good.end());
    }
    std::vector<ReceivedFrame> out = decoder.feed(stream, Nanos{0});
    decoder.finish(out);
    const LinkCounters& c = decoder.counters();
    EXPECT_EQ(out.size(), 4u) << "case " << i;
    EXPECT_EQ(c.framesAccepted, 4u) << "case " << i;
    EXPECT_EQ(c.*cases[i].counter, 1u) << "case " << i;
    EXPECT_EQ(damagedTotal(c), 1u) << "case " << i;
    EXPECT_EQ(c.resyncs, (cases[i].how == Damage::Inconsistent || cases[i].how == Damage::UnknownType ||
                          cases[i].how == Damage::SyncByte0)
                             ? 0u  // skipped whole: the decoder never lost step
                             : 1u)
        << "case " << i;
  }
}

TEST(SensorLinkCounters, AStreamWithAKnownNumberOfDamagedFramesSumsExactly) {
  // 400 frames; every third one after the first few is damaged in one of the known ways, in turn;
  // the last damaged frame is cut off by the end of the stream (incomplete).
  std::vector<Bytes> frames;
  std::vector<bool> damaged;
  const Damage ways[] = {Damage::PayloadBit, Damage::CrcBit,       Damage::OverBound, Damage::UnknownType,
                         Damage::BadTypeBit, Damage::Inconsistent, Damage::SyncByte0, Damage::SyncByte1,
                         Damage::BothSync,   Damage::Truncated};
  std::uint64_t expected[5] = {0, 0, 0, 0, 0};  // crc, over bound, malformed, unknown, incomplete
  int next = 0;
  for (std::uint32_t k = 0; k < 400; ++k) {
    Bytes frame = k % 25 == 24 ? health(k) : starList(k, static_cast<int>(k % 5));
    const bool hit = k > 3 && k % 3 == 0 && k % 25 != 24;
    if (hit) {
      const Damage how = ways[next++ % 10];
      frame = damage(starList(k, 2), how);
      switch (how) {
        case Damage::OverBound:
          ++expected[1];
          break;
        case Damage::Inconsistent:
        case Damage::SyncByte0:
        case Damage::BothSync:
          ++expected[2];
          break;
        case Damage::UnknownType:
          ++expected[3];
          break;
        default:
          ++expected[0];
          break;
      }
    }
    frames.push_back(frame);
    damaged.push_back(hit);
  }
  Bytes cut = starList(400, 3);
  cut.resize(cut.size() - 4);
  frames.push_back(cut);
  damaged.push_back(true);
  ++expected[4];

  Bytes stream;
  for (const Bytes& f : frames) stream.insert(stream.end(), f.begin(), f.end());
  const auto damagedCount = static_cast<std::uint64_t>(std::count(damaged.begin(), damaged.end(), true));

  // Fed in seeded random reads, as a link delivers them.
  std::mt19937 rng(20261216);
  std::uniform_int_distribution<std::size_t> readSize(1, 300);
  sc::FrameDecoder decoder;
  std::vector<ReceivedFrame> out;
  for (std::size_t at = 0; at < stream.size();) {
    const std::size_t n = std::min(readSize(rng), stream.size() - at);
    decoder.feed(std::span<const std::uint8_t>(stream).subspan(at, n), Nanos{0}, out);
    at += n;
  }
  decoder.finish(out);
  const LinkCounters& c = decoder.counters();
  EXPECT_EQ(c.framesAccepted, frames.size() - damagedCount);
  EXPECT_EQ(out.size(), frames.size() - damagedCount);
  EXPECT_EQ(c.crcErrors, expected[0]);
  EXPECT_EQ(c.lengthOverBound, expected[1]);
  EXPECT_EQ(c.malformed, expected[2]);
  EXPECT_EQ(c.unknownType, expected[3]);
  EXPECT_EQ(c.incompleteDropped, expected[4]);
  EXPECT_EQ(damagedTotal(c), damagedCount);
  EXPECT_EQ(c.bytesReceived, stream.size());
}

TEST(SensorLinkCounters, RandomSingleBitFlipsEachCountOnce) {
  // A bit flipped anywhere in a frame (sync, header, payload or CRC) costs that frame, once.
  std::mt19937 rng(7);
  std::uint64_t damagedCount = 0;
  Bytes stream;
  std::size_t frameCount = 0;
  for (std::uint32_t k = 0; k < 600; ++k) {
    Bytes frame = starList(k, static_cast<int>(k % 4));
    if (k > 0 && k % 2 == 1) {
      std::uniform_int_distribution<std::size_t> at(0, frame.size() - 1);
      std::uniform_int_distribution<int> bit(0, 7);
      frame[at(rng)] ^= static_cast<std::uint8_t>(1u << bit(rng));
      ++damagedCount;
    }
    stream.insert(stream.end(), frame.begin(), frame.end());
    ++frameCount;
  }
  sc::FrameDecoder decoder;
  std::vector<ReceivedFrame> out = decoder.feed(stream, Nanos{0});
  decoder.finish(out);
  const LinkCounters& c = decoder.counters();
  EXPECT_EQ(damagedTotal(c), damagedCount);
  EXPECT_EQ(c.framesAccepted, frameCount - damagedCount);
  // Each damaged frame sits between intact ones: one loss of step per damaged frame at most.
  EXPECT_LE(c.resyncs, damagedCount);
}

}  // namespace
}  // namespace sb::devices
