// Wire-level fault injection around any simulated instrument.

#include "devices/sim/fault_injection.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace sb::devices::sim {

namespace {

constexpr std::uint8_t kSync0 = 0xEB;
constexpr std::uint8_t kSync1 = 0x90;
constexpr std::size_t kFrameOverhead = 7;  // sync 2, type 1, length 2, CRC 2
constexpr std::size_t kMaxPayload = 1024;

bool units0(const std::set<std::uint64_t>& counts) {
  return counts.count(0) != 0;
}

}  // namespace

Status FaultSettings::validate() const {
  const std::pair<const char*, double> probabilities[] = {
      {"delayProbability", delayProbability},           {"dropUnitProbability", dropUnitProbability},
      {"garbleSyncProbability", garbleSyncProbability}, {"garbleLengthProbability", garbleLengthProbability},
      {"linkDropProbability", linkDropProbability},     {"dropByteProbability", dropByteProbability},
      {"garbleByteProbability", garbleByteProbability}};
  for (const auto& [name, p] : probabilities) {
    if (!(p >= 0.0 && p <= 1.0)) {
      return fail(Errc::InvalidArgument, std::string("fault injection: ") + name + " must be within 0 .. 1");
    }
  }
  if (delay.count() < 0) return fail(Errc::InvalidArgument, "fault injection: delay must not be negative");
  if (linkDropDuration.count() <= 0) {
    return fail(Errc::InvalidArgument, "fault injection: linkDropDuration must be positive");
  }
  for (const LinkDrop& drop : linkDrops) {
    if (drop.duration.count() <= 0) {
      return fail(Errc::InvalidArgument, "fault injection: every linkDrops entry needs a positive duration");
    }
  }
  if (units0(delayUnits) || units0(dropUnits) || units0(garbleSyncUnits) || units0(garbleLengthUnits) ||
      units0(dropBytes) || units0(garbleBytes)) {
    return fail(Errc::InvalidArgument, "fault injection: unit and byte counts are 1-based (0 given)");
  }
  return {};
}

namespace {
FaultSettings checked(FaultSettings settings) {
  if (auto ok = settings.validate(); !ok) throw std::invalid_argument(ok.error().message);
  std::sort(settings.linkDrops.begin(), settings.linkDrops.end(),
            [](const LinkDrop& a, const LinkDrop& b) { return a.at < b.at; });
  return settings;
}
}  // namespace

FaultyInstrument::FaultyInstrument(SimulatedInstrument& inner, FaultSettings settings)
    : inner_(inner), settings_(checked(std::move(settings))), rng_(settings_.seed) {
  scheduledDrops_ = settings_.linkDrops;
}

bool FaultyInstrument::draw(double probability) {
  // Zero-probability faults draw nothing, so enabling one kind does not reshuffle the others'
  // choices beyond what it must.
  if (probability <= 0.0) return false;
  return rng_.uniform() < probability;
}

void FaultyInstrument::startDrop(Nanos at, Nanos duration) {
  ++counters_.linkDrops;
  dropEndsAt_ = at + duration;
  for (const Pending& pending : queue_) counters_.bytesLostInDrops += pending.bytes.size();
  counters_.bytesLostInDrops += partial_.size();
  queue_.clear();
  partial_.clear();
  if (link_ != nullptr) link_->dropLink();
  inner_.linkReset(at);
}

void FaultyInstrument::updateLink(Nanos now) {
  for (;;) {
    if (dropEndsAt_ && now >= *dropEndsAt_) {
      const Nanos end = *dropEndsAt_;
      dropEndsAt_.reset();
      if (link_ != nullptr) link_->restoreLink();
      inner_.linkReset(end);
      continue;
    }
    if (!scheduledDrops_.empty() && scheduledDrops_.front().at <= now) {
      const LinkDrop drop = scheduledDrops_.front();
      scheduledDrops_.erase(scheduledDrops_.begin());
      if (dropEndsAt_) {
        dropEndsAt_ = std::max(*dropEndsAt_, drop.at + drop.duration);
      } else {
        startDrop(drop.at, drop.duration);
      }
      continue;
    }
    break;
  }
}

void FaultyInstrument::receive(std::span<const std::uint8_t> bytes, Nanos now) {
  updateLink(now);
  if (dropEndsAt_) {
    counters_.bytesLostInDrops += bytes.size();
    return;
  }
  inner_.receive(bytes, now);
}

void FaultyInstrument::cutUnits(Nanos now) {
  for (;;) {
    std::size_t length = 0;
    if (settings_.framing == OutputFraming::Lines) {
      const auto lf = std::find(partial_.begin(), partial_.end(), std::uint8_t{'\n'});
      if (lf == partial_.end()) return;
      length = static_cast<std::size_t>(lf - partial_.begin()) + 1;
    } else {
      if (partial_.empty()) return;
      if (partial_.size() >= 2 && partial_[0] == kSync0 && partial_[1] == kSync1) {
        if (partial_.size() < 5) return;
        const std::size_t payload = partial_[3] | (static_cast<std::size_t>(partial_[4]) << 8);
        if (payload > kMaxPayload) {
          length = partial_.size();  // not a frame the sensor writes: pass it on as it is
        } else if (partial_.size() < payload + kFrameOverhead) {
          return;
        } else {
          length = payload + kFrameOverhead;
        }
      } else if (partial_.size() == 1 && partial_[0] == kSync0) {
        return;
      } else {
        // Bytes before a sync word (none from a healthy sensor): one unit up to the next sync.
        length = 1;
        while (length < partial_.size() && partial_[length] != kSync0) ++length;
      }
    }
    std::vector<std::uint8_t> unit(partial_.begin(), partial_.begin() + static_cast<std::ptrdiff_t>(length));
    partial_.erase(partial_.begin(), partial_.begin() + static_cast<std::ptrdiff_t>(length));
    emitUnit(std::move(unit), now);
    if (dropEndsAt_) return;  // the unit started a link drop: everything after it is lost
  }
}

void FaultyInstrument::emitUnit(std::vector<std::uint8_t> unit, Nanos now) {
  const std::uint64_t n = ++counters_.units;
  if (draw(settings_.linkDropProbability)) {
    counters_.bytesLostInDrops += unit.size();
    startDrop(now, settings_.linkDropDuration);
    return;
  }
  if (settings_.dropUnits.count(n) != 0 || draw(settings_.dropUnitProbability)) {
    ++counters_.unitsDropped;
    return;
  }
  auto mask = [this] { return static_cast<std::uint8_t>(1 + rng_.nextU64() % 255); };
  const bool isFrame = settings_.framing == OutputFraming::SensorFrames && unit.size() >= kFrameOverhead &&
                       unit[0] == kSync0 && unit[1] == kSync1;
  if (isFrame && (settings_.garbleSyncUnits.count(n) != 0 || draw(settings_.garbleSyncProbability))) {
    unit[rng_.nextU64() % 2] ^= mask();
    ++counters_.syncGarbled;
  }
  if (isFrame && (settings_.garbleLengthUnits.count(n) != 0 || draw(settings_.garbleLengthProbability))) {
    unit[3 + rng_.nextU64() % 2] ^= mask();
    ++counters_.lengthGarbled;
  }
  std::vector<std::uint8_t> sent;
  sent.reserve(unit.size());
  for (std::uint8_t byte : unit) {
    const std::uint64_t index = ++bytesSent_;
    if (settings_.dropBytes.count(index) != 0 || draw(settings_.dropByteProbability)) {
      ++counters_.bytesDropped;
      continue;
    }
    if (settings_.garbleBytes.count(index) != 0 || draw(settings_.garbleByteProbability)) {
      byte ^= mask();
      ++counters_.bytesGarbled;
    }
    sent.push_back(byte);
  }
  Nanos due = now;
  if (settings_.delayUnits.count(n) != 0 || draw(settings_.delayProbability)) {
    due += std::chrono::duration_cast<Nanos>(settings_.delay);
    ++counters_.unitsDelayed;
  }
  // A byte stream keeps its order: what follows a held-back unit waits behind it.
  if (!queue_.empty()) due = std::max(due, queue_.back().due);
  if (!sent.empty()) queue_.push_back(Pending{due, std::move(sent)});
}

void FaultyInstrument::produce(Nanos now, std::vector<std::uint8_t>& out) {
  updateLink(now);
  std::vector<std::uint8_t> fresh;
  inner_.produce(now, fresh);
  if (dropEndsAt_) {
    counters_.bytesLostInDrops += fresh.size();
  } else {
    partial_.insert(partial_.end(), fresh.begin(), fresh.end());
    cutUnits(now);
  }
  while (!queue_.empty() && queue_.front().due <= now) {
    out.insert(out.end(), queue_.front().bytes.begin(), queue_.front().bytes.end());
    queue_.pop_front();
  }
}

std::optional<Nanos> FaultyInstrument::nextOutputAt() const {
  std::optional<Nanos> next = inner_.nextOutputAt();
  if (!queue_.empty() && (!next || queue_.front().due < *next)) next = queue_.front().due;
  return next;
}

std::optional<Nanos> FaultyInstrument::nextLinkEventAt() const {
  if (dropEndsAt_) return dropEndsAt_;
  if (!scheduledDrops_.empty()) return scheduledDrops_.front().at;
  return std::nullopt;
}

void FaultyInstrument::linkReset(Nanos now) {
  queue_.clear();
  partial_.clear();
  inner_.linkReset(now);
}

}  // namespace sb::devices::sim
