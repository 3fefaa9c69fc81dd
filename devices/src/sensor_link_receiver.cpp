#include "devices/sensor_link_receiver.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace sb::devices {

Status SensorLinkReceiverOptions::validate() const {
  if (readBufferBytes < 64) return fail(Errc::InvalidArgument, "sensor link: readBufferBytes must be >= 64");
  if (reconnectTimeout.count() < 0 || reconnectInterval.count() <= 0) {
    return fail(Errc::InvalidArgument,
                "sensor link: reconnectTimeout >= 0 and reconnectInterval > 0 required");
  }
  if (maxPendingFrames == 0) return fail(Errc::InvalidArgument, "sensor link: maxPendingFrames must be > 0");
  return {};
}

SensorLinkReceiver::SensorLinkReceiver(std::unique_ptr<ByteTransport> transport, Clock& clock,
                                       SensorLinkReceiverOptions options)
    : transport_(std::move(transport)), clock_(clock), options_(options), estimator_(options.clockOptions) {
  if (!transport_) throw std::invalid_argument("sensor link: no transport given");
  if (auto v = options_.validate(); !v) throw std::invalid_argument(v.error().message);
  buffer_.resize(options_.readBufferBytes);
}

Status SensorLinkReceiver::open() {
  if (!transport_->isOpen()) {
    if (auto o = transport_->open(); !o) {
      Error e = o.error();
      e.message = "sensor link: cannot open " + transport_->describe() + ": " + e.message;
      return tl::unexpected(std::move(e));
    }
  }
  decoder_.reset();
  opened_ = true;
  return {};
}

void SensorLinkReceiver::close() {
  transport_->close();
  opened_ = false;
  pending_.clear();
  decoder_.reset();
}

void SensorLinkReceiver::take(std::vector<ReceivedFrame>& frames) {
  if (!frames.empty()) {
    const std::lock_guard lock(snapshotMutex_);
    for (const auto& f : frames) estimator_.add(f);
  }
  for (auto& f : frames) pending_.push_back(std::move(f));
  frames.clear();
  while (pending_.size() > options_.maxPendingFrames) {
    pending_.pop_front();
    ++droppedPending_;
  }
}

void SensorLinkReceiver::publish() {
  LinkCounters c = decoder_.counters();
  c.reconnects = reconnects_;
  const std::lock_guard lock(snapshotMutex_);
  countersSnapshot_ = c;
  droppedSnapshot_ = droppedPending_;
}

Status SensorLinkReceiver::reconnect() {
  ++reconnects_;
  spdlog::warn("sensor link: {} lost, reconnecting", transport_->describe());
  // Whatever candidate was in progress can never complete now.
  decoder_.finish(scratch_);
  take(scratch_);
  decoder_.reset();
  transport_->close();
  const Nanos deadline = clock_.now() + options_.reconnectTimeout;
  for (;;) {
    auto o = transport_->open();
    if (o) {
      spdlog::info("sensor link: reconnected on {}", transport_->describe());
      publish();
      return {};
    }
    if (clock_.now() >= deadline) {
      opened_ = false;
      publish();
      return fail(Errc::Disconnected,
                  "sensor link: " + transport_->describe() + " not re-established within " +
                      std::to_string(options_.reconnectTimeout.count()) + " ms: " + o.error().message);
    }
    clock_.sleepFor(options_.reconnectInterval);
  }
}

Result<ReceivedFrame> SensorLinkReceiver::next(Nanos timeout) {
  if (!opened_) return fail(Errc::Disconnected, "sensor link: not open (next)");
  const Nanos deadline = clock_.now() + std::max(timeout, Nanos{0});
  while (pending_.empty()) {
    const Nanos now = clock_.now();
    if (now >= deadline) {
      decoder_.expire(now, scratch_);
      take(scratch_);
      publish();
      if (!pending_.empty()) break;
      return fail(Errc::Timeout,
                  "sensor link: no frame on " + transport_->describe() + " within " +
                      std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()) +
                      " ms");
    }
    // Short reads so that an incomplete candidate is expired on time even on a silent link.
    const Nanos slice = std::min<Nanos>(deadline - now, sensor_codec::kIncompleteTimeout);
    auto n = transport_->read(buffer_, slice);
    if (n) {
      decoder_.feed(std::span<const std::uint8_t>(buffer_.data(), *n), clock_.now(), scratch_);
      take(scratch_);
      publish();
      continue;
    }
    if (n.error().code == Errc::Timeout) {
      decoder_.expire(clock_.now(), scratch_);
      take(scratch_);
      continue;
    }
    if (n.error().code == Errc::Disconnected || !transport_->isOpen()) {
      if (auto r = reconnect(); !r) return tl::unexpected(r.error());
      continue;
    }
    Error e = n.error();
    e.message = "sensor link: reading " + transport_->describe() + ": " + e.message;
    return tl::unexpected(std::move(e));
  }
  ReceivedFrame frame = std::move(pending_.front());
  pending_.pop_front();
  return frame;
}

void SensorLinkReceiver::discardPending() {
  pending_.clear();
  if (!transport_->isOpen()) {
    decoder_.reset();
    return;
  }
  // What arrived is decoded before it is dropped, so that the damaged frames among it are counted
  // like any others (every damaged frame in exactly one counter); a frame begun here is completed
  // by the next read and judged by its exposure time like any frame.
  constexpr int kMaxDrainReads = 64;
  int reads = 0;
  for (; reads < kMaxDrainReads; ++reads) {
    auto n = transport_->read(buffer_, Nanos{0});
    if (!n) break;
    decoder_.feed(std::span<const std::uint8_t>(buffer_.data(), *n), clock_.now(), scratch_);
  }
  scratch_.clear();
  if (reads == kMaxDrainReads) {
    // A flood: drop the rest unread, and the half frame it would have completed.
    transport_->discardInput();
    decoder_.reset();
  }
  publish();
}

LinkCounters SensorLinkReceiver::counters() const {
  const std::lock_guard lock(snapshotMutex_);
  return countersSnapshot_;
}

SensorClockEstimate SensorLinkReceiver::clockEstimate() const {
  // Fitted here, on the reader's demand, rather than at every frame on the consumer's thread.
  const std::lock_guard lock(snapshotMutex_);
  return estimator_.estimate();
}

std::uint64_t SensorLinkReceiver::droppedPending() const {
  const std::lock_guard lock(snapshotMutex_);
  return droppedSnapshot_;
}

}  // namespace sb::devices
