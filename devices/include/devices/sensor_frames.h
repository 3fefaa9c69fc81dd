#pragma once
// The star sensor's frames as decoded values (../shared/protocols/star-sensor-link.md).
// The codec (sensor_codec.h) turns bytes into these and back; nothing here does I/O.

#include <cstdint>
#include <variant>
#include <vector>

namespace sb::devices {

namespace sensor_status {
inline constexpr std::uint16_t kOverTemperature = 1u << 0;
inline constexpr std::uint16_t kStrayLight = 1u << 1;
inline constexpr std::uint16_t kStarListTruncated = 1u << 2;
}  // namespace sensor_status

namespace star_flags {
inline constexpr std::uint8_t kSaturated = 1u << 0;
inline constexpr std::uint8_t kTouchesWindowEdge = 1u << 1;
inline constexpr std::uint8_t kBlended = 1u << 2;
}  // namespace star_flags

// The link's test port: RS-422 at 921600 baud 8N1; the lab's network bridge on TCP port 6100.
inline constexpr int kSensorSerialBaud = 921600;
inline constexpr int kSensorTcpPort = 6100;

inline constexpr int kMaxStarsPerList = 32;
inline constexpr int kMaxWindowSide = 15;
inline constexpr int kMaxPayloadBytes = 1024;

struct StarRecord {
  double xPx = 0.0;  // Q16.16 on the wire: always a multiple of 1/65536
  double yPx = 0.0;
  std::uint32_t greySum = 0;
  std::uint16_t peak = 0;
  std::uint8_t pixelCount = 0;
  std::uint8_t flags = 0;
  friend bool operator==(const StarRecord&, const StarRecord&) = default;
};

struct StarList {
  std::uint32_t frameCounter = 0;
  std::uint64_t exposureMidUs = 0;  // sensor clock, microseconds since power-up
  std::uint32_t exposureUs = 0;
  std::uint16_t status = 0;
  std::vector<StarRecord> stars;  // at most kMaxStarsPerList
  friend bool operator==(const StarList&, const StarList&) = default;
};

struct StarWindow {
  std::uint32_t frameCounter = 0;
  std::uint8_t starIndex = 0;
  std::uint16_t col0 = 0;
  std::uint16_t row0 = 0;
  std::uint8_t width = 0;           // 1 .. 15
  std::uint8_t height = 0;          // 1 .. 15
  std::vector<std::uint16_t> grey;  // row by row, width * height
  friend bool operator==(const StarWindow&, const StarWindow&) = default;
};

struct HealthFrame {
  std::uint64_t sensorTimeUs = 0;
  std::int16_t temperatureCentiC = 0;  // 0.01 degC
  std::uint16_t status = 0;
  std::uint32_t framesDroppedOnBoard = 0;
  friend bool operator==(const HealthFrame&, const HealthFrame&) = default;
};

using SensorFrame = std::variant<StarList, StarWindow, HealthFrame>;

// Every reason the receiver dropped bytes, so a session can report the link's health. Each damaged
// frame is counted once, in one of crcErrors .. incompleteDropped (FrameDecoder says how).
struct LinkCounters {
  std::uint64_t bytesReceived = 0;
  std::uint64_t framesAccepted = 0;  // good CRC, consistent length, known type
  std::uint64_t starLists = 0;
  std::uint64_t starWindows = 0;
  std::uint64_t healthFrames = 0;
  std::uint64_t crcErrors = 0;        // candidate dropped: CRC mismatch
  std::uint64_t lengthOverBound = 0;  // candidate dropped: N > 1024
  std::uint64_t malformed = 0;        // good CRC but length inconsistent with contents, or sync word damaged
  std::uint64_t unknownType = 0;      // good CRC, unknown type: skipped whole
  std::uint64_t incompleteDropped = 0;  // candidate still incomplete after 100 ms or at end of stream
  std::uint64_t resyncs = 0;            // times the decoder lost step with the stream (not frames)
  std::uint64_t bytesDiscarded = 0;     // bytes skipped while hunting for sync
  std::uint64_t reconnects = 0;         // transport re-opened by the driver
  friend bool operator==(const LinkCounters&, const LinkCounters&) = default;
};

}  // namespace sb::devices
