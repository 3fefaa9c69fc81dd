// Star sensor frames (../shared/protocols/star-sensor-link.md): CRC, Q16.16 and the encoders,
// byte for byte. The expected bytes below were written from the ICD's tables (fields little-endian,
// CRC-16/CCITT-FALSE over type, length and payload, stored little-endian), not from the encoder.

#include "devices/sensor_codec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <vector>

namespace sb::devices {
namespace {

namespace sc = sensor_codec;
using Bytes = std::vector<std::uint8_t>;

std::span<const std::uint8_t> asBytes(std::string_view text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

// Health: time 0x0102030405060708 us, -12.34 degC, status 0x0005, 7 frames dropped.
const Bytes kHealthBytes{0xEB, 0x90, 0x03, 0x10, 0x00, 0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02,
                         0x01, 0x2E, 0xFB, 0x05, 0x00, 0x07, 0x00, 0x00, 0x00, 0x40, 0xC2};
HealthFrame healthFrame() {
  return HealthFrame{0x0102030405060708ull, -1234, 5, 7};
}

// Star list: counter 0x11223344, mid 1 s, exposure 140 ms, stray light, two stars:
// (511.5, -1.25) grey 123456 peak 4095 9 px saturated|blended, and (+half LSB, -half LSB).
const Bytes kStarListBytes{0xEB, 0x90, 0x01, 0x33, 0x00, 0x44, 0x33, 0x22, 0x11, 0x40, 0x42, 0x0F,
                           0x00, 0x00, 0x00, 0x00, 0x00, 0xE0, 0x22, 0x02, 0x00, 0x02, 0x00, 0x02,
                           0x00, 0x80, 0xFF, 0x01, 0x00, 0xC0, 0xFE, 0xFF, 0x40, 0xE2, 0x01, 0x00,
                           0xFF, 0x0F, 0x09, 0x05, 0x01, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0xFF,
                           0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x55, 0x74};
StarList starList() {
  StarList list;
  list.frameCounter = 0x11223344;
  list.exposureMidUs = 1000000;
  list.exposureUs = 140000;
  list.status = sensor_status::kStrayLight;
  list.stars.push_back(
      StarRecord{511.5, -1.25, 123456, 4095, 9, star_flags::kSaturated | star_flags::kBlended});
  list.stars.push_back(StarRecord{0.5 / 65536.0, -0.5 / 65536.0, 0, 0, 0, 0});
  return list;
}

// Star window: counter 5, star 1, first pixel (0x0203, 0x0405), 2 x 1 pixels 0x1234, 0xABCD.
const Bytes kStarWindowBytes{0xEB, 0x90, 0x02, 0x0F, 0x00, 0x05, 0x00, 0x00, 0x00, 0x01, 0x03,
                             0x02, 0x05, 0x04, 0x02, 0x01, 0x34, 0x12, 0xCD, 0xAB, 0x02, 0xDD};
StarWindow starWindow() {
  return StarWindow{5, 1, 0x0203, 0x0405, 2, 1, {0x1234, 0xABCD}};
}

// An empty star list, all fields zero.
const Bytes kEmptyListBytes{0xEB, 0x90, 0x01, 0x13, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
                            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x9A, 0x12};

TEST(SensorCrc, CcittFalseCheckValue) {
  EXPECT_EQ(sc::crc16(asBytes("123456789")), 0x29B1);
  EXPECT_EQ(sc::crc16(asBytes("")), 0xFFFF);
  // Chained updates equal one pass.
  EXPECT_EQ(sc::crc16(asBytes("6789"), sc::crc16(asBytes("12345"))), 0x29B1);
}

TEST(SensorQ16, RoundsToNearestWithTiesAwayFromZero) {
  EXPECT_EQ(sc::toQ16(511.5).value(), 33521664);
  EXPECT_EQ(sc::toQ16(0.5 / 65536).value(), 1);
  EXPECT_EQ(sc::toQ16(-0.5 / 65536).value(), -1);
  EXPECT_EQ(sc::toQ16(1.5 / 65536).value(), 2);
  EXPECT_EQ(sc::toQ16(2.5 / 65536).value(), 3);  // not banker's rounding
  EXPECT_EQ(sc::toQ16(-2.5 / 65536).value(), -3);
  EXPECT_EQ(sc::toQ16(0.49 / 65536).value(), 0);
  EXPECT_EQ(sc::toQ16(-32768.0).value(), INT32_MIN);
  EXPECT_EQ(sc::toQ16(2147483647.0 / 65536).value(), INT32_MAX);
  EXPECT_DOUBLE_EQ(sc::fromQ16(-81920), -1.25);
}

TEST(SensorQ16, RefusesWhatDoesNotFitInsteadOfWrapping) {
  for (double px : std::initializer_list<double>{32768.0, -32768.0 - 0.5 / 65536, 1e12, -1e300, std::nan(""),
                                                 INFINITY, -INFINITY}) {
    const auto q = sc::toQ16(px);
    ASSERT_FALSE(q) << px;
    EXPECT_EQ(q.error().code, Errc::InvalidArgument);
  }
}

TEST(SensorEncode, HandBuiltFramesByteForByte) {
  EXPECT_EQ(sc::encode(healthFrame()).value(), kHealthBytes);
  EXPECT_EQ(sc::encode(starList()).value(), kStarListBytes);
  EXPECT_EQ(sc::encode(starWindow()).value(), kStarWindowBytes);
  EXPECT_EQ(sc::encode(StarList{}).value(), kEmptyListBytes);
  Bytes out{0xAA};
  ASSERT_TRUE(sc::encodeInto(SensorFrame{healthFrame()}, out));
  EXPECT_EQ(out.size(), 1 + kHealthBytes.size());
  EXPECT_EQ(out[0], 0xAA);
  EXPECT_TRUE(std::equal(kHealthBytes.begin(), kHealthBytes.end(), out.begin() + 1));
}

TEST(SensorEncode, MaximalFramesFitTheBound) {
  StarList list;
  list.stars.assign(32, StarRecord{1.0, 2.0, 3, 4, 5, 6});
  const auto bytes = sc::encode(list).value();
  EXPECT_EQ(bytes.size(), 5u + 19 + 16 * 32 + 2);
  StarWindow window{1, 0, 0, 0, 15, 15, std::vector<std::uint16_t>(225, 7)};
  EXPECT_EQ(sc::encode(window).value().size(), 5u + 11 + 2 * 225 + 2);
}

TEST(SensorEncode, RefusesOutOfRangeContents) {
  StarList tooMany;
  tooMany.stars.resize(33);
  EXPECT_EQ(sc::encode(tooMany).error().code, Errc::InvalidArgument);
  StarList badX = starList();
  badX.stars[1].xPx = std::nan("");
  EXPECT_EQ(sc::encode(badX).error().code, Errc::InvalidArgument);
  StarList farY = starList();
  farY.stars[0].yPx = 40000.0;
  EXPECT_EQ(sc::encode(farY).error().code, Errc::InvalidArgument);
  EXPECT_FALSE(sc::encode(StarWindow{1, 0, 0, 0, 0, 1, {}}));
  EXPECT_FALSE(sc::encode(StarWindow{1, 0, 0, 0, 16, 1, std::vector<std::uint16_t>(16)}));
  EXPECT_FALSE(sc::encode(StarWindow{1, 0, 0, 0, 1, 16, std::vector<std::uint16_t>(16)}));
  EXPECT_FALSE(sc::encode(StarWindow{1, 0, 0, 0, 2, 2, std::vector<std::uint16_t>(3)}));
  Bytes out{1, 2, 3};
  EXPECT_FALSE(sc::encodeInto(SensorFrame{tooMany}, out));
  EXPECT_EQ(out, (Bytes{1, 2, 3}));  // unchanged on failure
}

TEST(SensorDecodePayload, DecodesTheHandBuiltPayloads) {
  const auto payload = [](const Bytes& frame) {
    return std::span<const std::uint8_t>(frame).subspan(5, frame.size() - 7);
  };
  EXPECT_EQ(std::get<HealthFrame>(sc::decodePayload(3, payload(kHealthBytes)).value()), healthFrame());
  EXPECT_EQ(std::get<StarWindow>(sc::decodePayload(2, payload(kStarWindowBytes)).value()), starWindow());
  const auto list = std::get<StarList>(sc::decodePayload(1, payload(kStarListBytes)).value());
  StarList expected = starList();
  expected.stars[1].xPx = 1.0 / 65536;  // the half LSB went out rounded away from zero
  expected.stars[1].yPx = -1.0 / 65536;
  EXPECT_EQ(list, expected);
  EXPECT_EQ(sc::decodePayload(9, payload(kHealthBytes)).error().code, Errc::Protocol);
}

}  // namespace
}  // namespace sb::devices
