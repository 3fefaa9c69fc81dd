#include "devices/sensor_codec.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>

namespace sb::devices::sensor_codec {
namespace {

// Slicing-by-8 tables: kCrcTables[k][x] is the CRC register contribution of byte x followed by
// k zero bytes, so eight bytes fold into the register with eight independent look-ups.
using CrcTables = std::array<std::array<std::uint16_t, 256>, 8>;
constexpr CrcTables makeCrcTables() {
  CrcTables tables{};
  for (unsigned i = 0; i < 256; ++i) {
    unsigned crc = i << 8;
    for (int bit = 0; bit < 8; ++bit) crc = (crc & 0x8000u) ? ((crc << 1) ^ 0x1021u) : (crc << 1);
    tables[0][i] = static_cast<std::uint16_t>(crc & 0xFFFFu);
  }
  for (std::size_t k = 1; k < 8; ++k) {
    for (unsigned i = 0; i < 256; ++i) {
      const unsigned prev = tables[k - 1][i];
      tables[k][i] = static_cast<std::uint16_t>(((prev << 8) ^ tables[0][prev >> 8]) & 0xFFFFu);
    }
  }
  return tables;
}
constexpr CrcTables kCrcTables = makeCrcTables();

std::uint16_t readU16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t readU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
std::uint64_t readU64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(readU32(p)) | (static_cast<std::uint64_t>(readU32(p + 4)) << 32);
}

void putU8(std::vector<std::uint8_t>& out, unsigned v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFFu));
}
void putU16(std::vector<std::uint8_t>& out, unsigned v) {
  putU8(out, v);
  putU8(out, v >> 8);
}
void putU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  putU16(out, v & 0xFFFFu);
  putU16(out, v >> 16);
}
void putU64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  putU32(out, static_cast<std::uint32_t>(v & 0xFFFFFFFFu));
  putU32(out, static_cast<std::uint32_t>(v >> 32));
}

// Writes sync, type and length, leaving the payload to the caller and the CRC to finishFrame().
void beginFrame(std::vector<std::uint8_t>& out, std::uint8_t type, std::size_t payloadBytes) {
  putU8(out, kSync0);
  putU8(out, kSync1);
  putU8(out, type);
  putU16(out, static_cast<unsigned>(payloadBytes));
}
void finishFrame(std::vector<std::uint8_t>& out, std::size_t frameStart) {
  const std::uint16_t crc = crc16(std::span<const std::uint8_t>(out).subspan(frameStart + 2));
  putU16(out, crc);
}

tl::unexpected<Error> malformed(std::string message) {
  return fail(Errc::Protocol, std::move(message));
}

}  // namespace

std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  const std::uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
  const auto& t = kCrcTables;
  while (n >= 8) {
    const unsigned v = t[7][(crc >> 8) ^ p[0]] ^ t[6][(crc & 0xFFu) ^ p[1]] ^ t[5][p[2]] ^ t[4][p[3]] ^
                       t[3][p[4]] ^ t[2][p[5]] ^ t[1][p[6]] ^ t[0][p[7]];
    crc = static_cast<std::uint16_t>(v);
    p += 8;
    n -= 8;
  }
  for (; n > 0; --n, ++p) crc = static_cast<std::uint16_t>((crc << 8) ^ t[0][((crc >> 8) ^ *p) & 0xFFu]);
  return crc;
}

Result<std::int32_t> toQ16(double px) {
  const double scaled = px * 65536.0;  // exact: a power of two
  if (!std::isfinite(scaled)) {
    return fail(Errc::InvalidArgument,
                "sensor codec: centroid " + std::to_string(px) + " px is not finite in Q16.16");
  }
  const double rounded = std::round(scaled);  // halfway cases away from zero
  if (rounded < -2147483648.0 || rounded > 2147483647.0) {
    return fail(Errc::InvalidArgument, "sensor codec: centroid " + std::to_string(px) +
                                           " px is outside the Q16.16 range -32768 .. 32768");
  }
  return static_cast<std::int32_t>(rounded);
}

Status encodeInto(const SensorFrame& frame, std::vector<std::uint8_t>& out) {
  const std::size_t frameStart = out.size();
  if (const auto* list = std::get_if<StarList>(&frame)) {
    if (list->stars.size() > static_cast<std::size_t>(kMaxStarsPerList)) {
      return fail(Errc::InvalidArgument,
                  "sensor codec: star list of frame " + std::to_string(list->frameCounter) + " has " +
                      std::to_string(list->stars.size()) + " stars, at most 32 fit a frame");
    }
    std::array<std::int32_t, 2 * kMaxStarsPerList> q;  // every star's place checked before a byte is written
    for (std::size_t i = 0; i < list->stars.size(); ++i) {
      auto x = toQ16(list->stars[i].xPx);
      if (!x) return tl::unexpected(x.error());
      auto y = toQ16(list->stars[i].yPx);
      if (!y) return tl::unexpected(y.error());
      q[2 * i] = *x;
      q[2 * i + 1] = *y;
    }
    beginFrame(out, kTypeStarList, kStarListFixedBytes + kStarRecordBytes * list->stars.size());
    putU32(out, list->frameCounter);
    putU64(out, list->exposureMidUs);
    putU32(out, list->exposureUs);
    putU16(out, list->status);
    putU8(out, static_cast<unsigned>(list->stars.size()));
    for (std::size_t i = 0; i < list->stars.size(); ++i) {
      const StarRecord& star = list->stars[i];
      putU32(out, static_cast<std::uint32_t>(q[2 * i]));
      putU32(out, static_cast<std::uint32_t>(q[2 * i + 1]));
      putU32(out, star.greySum);
      putU16(out, star.peak);
      putU8(out, star.pixelCount);
      putU8(out, star.flags);
    }
  } else if (const auto* window = std::get_if<StarWindow>(&frame)) {
    if (window->width < 1 || window->width > kMaxWindowSide || window->height < 1 ||
        window->height > kMaxWindowSide) {
      return fail(Errc::InvalidArgument, "sensor codec: star window of frame " +
                                             std::to_string(window->frameCounter) + " is " +
                                             std::to_string(window->width) + " x " +
                                             std::to_string(window->height) + ", sides must be 1 .. 15");
    }
    const std::size_t pixels = static_cast<std::size_t>(window->width) * window->height;
    if (window->grey.size() != pixels) {
      return fail(Errc::InvalidArgument, "sensor codec: star window of frame " +
                                             std::to_string(window->frameCounter) + " has " +
                                             std::to_string(window->grey.size()) + " grey levels for " +
                                             std::to_string(pixels) + " pixels");
    }
    beginFrame(out, kTypeStarWindow, kStarWindowFixedBytes + 2 * pixels);
    putU32(out, window->frameCounter);
    putU8(out, window->starIndex);
    putU16(out, window->col0);
    putU16(out, window->row0);
    putU8(out, window->width);
    putU8(out, window->height);
    for (std::uint16_t g : window->grey) putU16(out, g);
  } else {
    const auto& health = std::get<HealthFrame>(frame);
    beginFrame(out, kTypeHealth, kHealthBytes);
    putU64(out, health.sensorTimeUs);
    putU16(out, static_cast<std::uint16_t>(health.temperatureCentiC));
    putU16(out, health.status);
    putU32(out, health.framesDroppedOnBoard);
  }
  finishFrame(out, frameStart);
  return {};
}

Result<std::vector<std::uint8_t>> encode(const SensorFrame& frame) {
  std::vector<std::uint8_t> out;
  auto status = encodeInto(frame, out);
  if (!status) return tl::unexpected(status.error());
  return out;
}
Result<std::vector<std::uint8_t>> encode(const StarList& list) {
  return encode(SensorFrame{list});
}
Result<std::vector<std::uint8_t>> encode(const StarWindow& window) {
  return encode(SensorFrame{window});
}
Result<std::vector<std::uint8_t>> encode(const HealthFrame& health) {
  return encode(SensorFrame{health});
}

Result<SensorFrame> decodePayload(std::uint8_t type, std::span<const std::uint8_t> payload) {
  const std::size_t n = payload.size();
  const std::uint8_t* p = payload.data();
  switch (type) {
    case kTypeStarList: {
      if (n < kStarListFixedBytes || (n - kStarListFixedBytes) % kStarRecordBytes != 0) {
        return malformed("star list of " + std::to_string(n) + " bytes is not 19 + 16 K");
      }
      const std::size_t k = (n - kStarListFixedBytes) / kStarRecordBytes;
      if (k > static_cast<std::size_t>(kMaxStarsPerList) || p[18] != k) {
        return malformed("star list of " + std::to_string(n) + " bytes holds " + std::to_string(k) +
                         " records but says " + std::to_string(p[18]) + " stars");
      }
      // Built in place: moving a filled struct into the variant trips GCC's maybe-uninitialized.
      SensorFrame frame{std::in_place_type<StarList>};
      StarList& list = std::get<StarList>(frame);
      list.frameCounter = readU32(p);
      list.exposureMidUs = readU64(p + 4);
      list.exposureUs = readU32(p + 12);
      list.status = readU16(p + 16);
      list.stars.resize(k);
      for (std::size_t i = 0; i < k; ++i) {
        const std::uint8_t* r = p + kStarListFixedBytes + kStarRecordBytes * i;
        StarRecord& star = list.stars[i];
        star.xPx = fromQ16(static_cast<std::int32_t>(readU32(r)));
        star.yPx = fromQ16(static_cast<std::int32_t>(readU32(r + 4)));
        star.greySum = readU32(r + 8);
        star.peak = readU16(r + 12);
        star.pixelCount = r[14];
        star.flags = r[15];
      }
      return frame;
    }
    case kTypeStarWindow: {
      if (n < kStarWindowFixedBytes) {
        return malformed("star window of " + std::to_string(n) + " bytes is shorter than its 11-byte header");
      }
      const unsigned w = p[9];
      const unsigned h = p[10];
      if (w < 1 || w > static_cast<unsigned>(kMaxWindowSide) || h < 1 ||
          h > static_cast<unsigned>(kMaxWindowSide) || n != kStarWindowFixedBytes + 2u * w * h) {
        return malformed("star window of " + std::to_string(n) + " bytes says " + std::to_string(w) + " x " +
                         std::to_string(h) + " pixels");
      }
      SensorFrame frame{std::in_place_type<StarWindow>};
      StarWindow& window = std::get<StarWindow>(frame);
      window.frameCounter = readU32(p);
      window.starIndex = p[4];
      window.col0 = readU16(p + 5);
      window.row0 = readU16(p + 7);
      window.width = static_cast<std::uint8_t>(w);
      window.height = static_cast<std::uint8_t>(h);
      window.grey.resize(static_cast<std::size_t>(w) * h);
      for (std::size_t i = 0; i < window.grey.size(); ++i)
        window.grey[i] = readU16(p + kStarWindowFixedBytes + 2 * i);
      return frame;
    }
    case kTypeHealth: {
      if (n != kHealthBytes) return malformed("health frame of " + std::to_string(n) + " bytes, not 16");
      SensorFrame frame{std::in_place_type<HealthFrame>};
      HealthFrame& health = std::get<HealthFrame>(frame);
      health.sensorTimeUs = readU64(p);
      health.temperatureCentiC = static_cast<std::int16_t>(readU16(p + 8));
      health.status = readU16(p + 10);
      health.framesDroppedOnBoard = readU32(p + 12);
      return frame;
    }
    default:
      return malformed("unknown frame type " + std::to_string(type));
  }
}

// ---- FrameDecoder ----

void FrameDecoder::feed(std::span<const std::uint8_t> bytes, Nanos arrivedAt,
                        std::vector<ReceivedFrame>& out) {
  expire(arrivedAt, out);
  if (bytes.empty()) return;
  counters_.bytesReceived += bytes.size();
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
  chunks_.push_back(Chunk{startOffset_ + bufferedBytes(), arrivedAt});
  process(out);
}

void FrameDecoder::expire(Nanos now, std::vector<ReceivedFrame>& out) {
  // Re-hunting the bytes behind a dropped candidate may find another candidate that is just as
  // old; drop until the pending one is young enough.
  while (candidate_ && now - candidateSyncAt_ > kIncompleteTimeout) {
    ++counters_.incompleteDropped;
    rejectCandidate();
    process(out);
  }
}

void FrameDecoder::finish(std::vector<ReceivedFrame>& out) {
  process(out);
  while (candidate_) {
    ++counters_.incompleteDropped;
    rejectCandidate();
    process(out);
  }
  counters_.bytesDiscarded += bufferedBytes();
  startOffset_ += bufferedBytes();
  buffer_.clear();
  chunks_.clear();
  start_ = 0;
}

void FrameDecoder::reset() {
  startOffset_ += bufferedBytes();
  buffer_.clear();
  chunks_.clear();
  start_ = 0;
  candidate_ = false;
  damagedSync_ = false;
  inSync_ = false;  // a new stream may begin anywhere
}

void FrameDecoder::loseSync() {
  if (inSync_) ++counters_.resyncs;
  inSync_ = false;
}

void FrameDecoder::rejectCandidate() {
  // The hunt resumes at the byte after the rejected sync word; after a damaged one at its second
  // byte, which may begin the real sync word (a stray byte before an intact frame).
  const std::size_t skip = damagedSync_ ? 1 : 2;
  counters_.bytesDiscarded += skip;
  loseSync();
  start_ += skip;
  startOffset_ += skip;
  candidate_ = false;
  damagedSync_ = false;
}

Nanos FrameDecoder::arrivalOf(std::uint64_t offset) const {
  const auto it = std::upper_bound(chunks_.begin(), chunks_.end(), offset,
                                   [](std::uint64_t o, const Chunk& c) { return o < c.endOffset; });
  return it == chunks_.end() ? chunks_.back().arrivedAt : it->arrivedAt;
}

void FrameDecoder::process(std::vector<ReceivedFrame>& out) {
  while (step(out) == Step::Progress) {
  }
  compact();
}

FrameDecoder::Step FrameDecoder::step(std::vector<ReceivedFrame>& out) {
  const std::uint8_t* data = buffer_.data();
  const std::size_t end = buffer_.size();
  if (!candidate_ && inSync_) {
    // Right after a frame the next one must begin here (the sensor writes frames back to back): a
    // damaged sync word is a damaged frame, not noise to hunt through uncounted.
    if (end - start_ < 2) return Step::NeedMore;
    const bool sync0 = data[start_] == kSync0;
    const bool sync1 = data[start_ + 1] == kSync1;
    if (sync0 != sync1) {
      // One sync byte damaged: its header still tells where the frame ends.
      candidate_ = true;
      damagedSync_ = true;
      candidateSyncAt_ = arrivalOf(startOffset_ + 1);
    } else if (!sync0) {
      // No frame's beginning at all (bytes lost or garbled there): one damaged frame, then hunt.
      ++counters_.malformed;
      loseSync();
    }
  }
  if (!candidate_) {
    std::size_t i = start_;
    while (i < end) {
      const void* hit = std::memchr(data + i, kSync0, end - i);
      if (hit == nullptr) {
        i = end;
        break;
      }
      i = static_cast<std::size_t>(static_cast<const std::uint8_t*>(hit) - data);
      if (i + 1 >= end || data[i + 1] == kSync1) break;  // a sync word, or an 0xEB that may begin one
      ++i;
    }
    counters_.bytesDiscarded += i - start_;
    startOffset_ += i - start_;
    start_ = i;
    if (end - start_ < 2) return Step::NeedMore;
    candidate_ = true;
    damagedSync_ = false;
    candidateSyncAt_ = arrivalOf(startOffset_ + 1);
  }
  const std::size_t avail = end - start_;
  if (avail < kHeaderBytes) return Step::NeedMore;
  const std::uint8_t* frame = data + start_;
  const std::size_t n = readU16(frame + 3);
  // The bound is checked before any payload is waited for.
  if (n > static_cast<std::size_t>(kMaxPayloadBytes)) {
    ++counters_.lengthOverBound;
    rejectCandidate();
    return Step::Progress;
  }
  const std::size_t total = kHeaderBytes + n + kCrcBytes;
  if (avail < total) return Step::NeedMore;
  const std::uint16_t crc = crc16(std::span<const std::uint8_t>(frame + 2, 3 + n));
  if (crc != readU16(frame + kHeaderBytes + n)) {
    ++counters_.crcErrors;
    rejectCandidate();
    return Step::Progress;
  }
  const std::uint8_t type = frame[2];
  if (damagedSync_) {
    // Intact contents behind a damaged sync word: not trusted, skipped whole, still in step.
    ++counters_.malformed;
    counters_.bytesDiscarded += total;
  } else if (type == kTypeStarList || type == kTypeStarWindow || type == kTypeHealth) {
    auto decoded = decodePayload(type, std::span<const std::uint8_t>(frame + kHeaderBytes, n));
    if (decoded) {
      ++counters_.framesAccepted;
      if (type == kTypeStarList) ++counters_.starLists;
      if (type == kTypeStarWindow) ++counters_.starWindows;
      if (type == kTypeHealth) ++counters_.healthFrames;
      out.push_back(ReceivedFrame{std::move(*decoded), arrivalOf(startOffset_ + total - 1)});
    } else {
      ++counters_.malformed;
      counters_.bytesDiscarded += total;
    }
  } else {
    ++counters_.unknownType;
    counters_.bytesDiscarded += total;
  }
  start_ += total;
  startOffset_ += total;
  candidate_ = false;
  damagedSync_ = false;
  inSync_ = true;
  return Step::Progress;
}

void FrameDecoder::compact() {
  while (!chunks_.empty() && chunks_.front().endOffset <= startOffset_) chunks_.pop_front();
  if (start_ == buffer_.size()) {
    buffer_.clear();
    start_ = 0;
  } else if (start_ > 0 && (start_ >= 4096 || start_ * 2 >= buffer_.size())) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
    start_ = 0;
  }
}

}  // namespace sb::devices::sensor_codec
