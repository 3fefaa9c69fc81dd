#pragma once
// The star sensor's binary frames (../shared/protocols/star-sensor-link.md): CRC, encoders (used
// by the simulated sensor) and the host's streaming decoder. Pure: bytes in, values out; time is
// passed in. docs/protocols.md lists the choices made where the ICD is silent.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "analysis/result.h"
#include "devices/clock.h"
#include "devices/sensor_frames.h"
#include "devices/star_sensor_link.h"

namespace sb::devices::sensor_codec {

inline constexpr std::uint8_t kSync0 = 0xEB;
inline constexpr std::uint8_t kSync1 = 0x90;
inline constexpr std::uint8_t kTypeStarList = 0x01;
inline constexpr std::uint8_t kTypeStarWindow = 0x02;
inline constexpr std::uint8_t kTypeHealth = 0x03;
inline constexpr std::size_t kHeaderBytes = 5;  // sync, type, length
inline constexpr std::size_t kCrcBytes = 2;
inline constexpr std::size_t kStarListFixedBytes = 19;
inline constexpr std::size_t kStarRecordBytes = 16;
inline constexpr std::size_t kStarWindowFixedBytes = 11;
inline constexpr std::size_t kHealthBytes = 16;
// The sensor writes frames whole: a candidate not complete this long after its sync word is dropped.
inline constexpr Nanos kIncompleteTimeout = std::chrono::milliseconds(100);

// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final xor ("123456789" -> 0x29B1).
std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF);

// Pixels to signed Q16.16, rounded to nearest with ties away from zero. A value outside the i32
// range, or non-finite, is InvalidArgument (never wrapped).
Result<std::int32_t> toQ16(double px);
inline double fromQ16(std::int32_t q) {
  return static_cast<double>(q) / 65536.0;
}

// Whole frames, sync to CRC. Refused (InvalidArgument) rather than wrapped or truncated: more than
// 32 stars, a centroid outside Q16.16, a window side outside 1 .. 15, grey.size() != W * H.
Result<std::vector<std::uint8_t>> encode(const StarList& list);
Result<std::vector<std::uint8_t>> encode(const StarWindow& window);
Result<std::vector<std::uint8_t>> encode(const HealthFrame& health);
Result<std::vector<std::uint8_t>> encode(const SensorFrame& frame);
// Appends to `out` (no allocation once `out` has grown); on failure `out` is unchanged.
Status encodeInto(const SensorFrame& frame, std::vector<std::uint8_t>& out);

// Decodes a payload whose CRC and type are already checked; Errc::Protocol when the length is
// inconsistent with the contents (the decoder counts those as malformed).
Result<SensorFrame> decodePayload(std::uint8_t type, std::span<const std::uint8_t> payload);

// The host's receiver. Feed it every read, split anywhere, with the host time the read returned;
// it yields each accepted frame stamped with the arrival time of its last byte and counts every
// reason bytes were dropped (LinkCounters; reconnects is the driver's to count).
//
// Counting: bytesReceived = bytes of accepted frames + bytesDiscarded + bufferedBytes(), where
// bytesDiscarded covers bytes skipped while hunting (including the two sync bytes of every
// rejected candidate) and the bytes of frames skipped whole.
//
// Every damaged frame lands in exactly one of crcErrors, lengthOverBound, malformed, unknownType
// and incompleteDropped (the first check it fails, in that order of the header: bound, then
// completeness, then CRC, then type and contents). A frame whose sync word is damaged is found
// where the previous frame ended (frames are back to back): with one sync byte intact its header
// is checked as any candidate's and, if its CRC is good, it is skipped whole as malformed; with
// neither, it counts as one malformed frame and the hunt starts there. Not counted: bytes before
// the first frame of a stream, and a frame with a damaged sync word that directly follows another
// rejected frame (the hunt skips both; the first one is counted).
// resyncs counts how often the decoder lost step with the stream (a rejected candidate or a
// damaged sync word right after an intact frame), not frames: a burst of damage costs one.
//
// One thread; not thread-safe.
class FrameDecoder {
 public:
  // Appends the frames completed by `bytes` to `out`. Before the bytes are taken, a candidate
  // pending for more than kIncompleteTimeout at `arrivedAt` is dropped (as expire()).
  void feed(std::span<const std::uint8_t> bytes, Nanos arrivedAt, std::vector<ReceivedFrame>& out);
  std::vector<ReceivedFrame> feed(std::span<const std::uint8_t> bytes, Nanos arrivedAt) {
    std::vector<ReceivedFrame> out;
    feed(bytes, arrivedAt, out);
    return out;
  }
  // Drops every candidate whose sync word arrived more than kIncompleteTimeout before `now`
  // (frames found while re-hunting the buffered bytes are appended to `out`).
  void expire(Nanos now, std::vector<ReceivedFrame>& out);
  std::vector<ReceivedFrame> expire(Nanos now) {
    std::vector<ReceivedFrame> out;
    expire(now, out);
    return out;
  }
  // End of stream: every pending candidate is incomplete and dropped; the buffer ends empty.
  void finish(std::vector<ReceivedFrame>& out);
  std::vector<ReceivedFrame> finish() {
    std::vector<ReceivedFrame> out;
    finish(out);
    return out;
  }
  // Forgets buffered bytes without counting them (a new connection); counters are kept.
  void reset();

  const LinkCounters& counters() const { return counters_; }
  std::size_t bufferedBytes() const { return buffer_.size() - start_; }

 private:
  struct Chunk {
    std::uint64_t endOffset;  // stream offset one past the chunk's last byte
    Nanos arrivedAt;
  };
  enum class Step { NeedMore, Progress };

  void process(std::vector<ReceivedFrame>& out);
  Step step(std::vector<ReceivedFrame>& out);
  void rejectCandidate();
  void loseSync();
  Nanos arrivalOf(std::uint64_t offset) const;
  void compact();

  std::vector<std::uint8_t> buffer_;
  std::size_t start_ = 0;          // first unconsumed byte in buffer_
  std::uint64_t startOffset_ = 0;  // stream offset of buffer_[start_]
  std::deque<Chunk> chunks_;       // arrival times of the buffered bytes
  bool candidate_ = false;         // buffer_[start_] begins a sync word being completed
  bool damagedSync_ = false;       // ... with one of its two sync bytes damaged
  bool inSync_ = false;            // the last thing decoded was a whole frame: the next begins at start_
  Nanos candidateSyncAt_{0};
  LinkCounters counters_;
};

}  // namespace sb::devices::sensor_codec
