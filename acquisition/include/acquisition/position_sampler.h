#pragma once
// The frames of one position: read from the sensor link until the position has its valid samples,
// each star list discarded (exposure begun before the settle instant), rejected (ValidationPolicy)
// or mapped to a SampleRecord; raw windows of the accepted samples and health frames kept beside
// them. The runner moves and settles; the sampler only reads. Rules: docs/runner.md, "Per position".
//
// Threading: the runner's thread only; the stop-now flag may be set from any thread.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "acquisition/campaign_config.h"
#include "acquisition/fault_policy.h"
#include "analysis/enum_names.h"
#include "db/records.h"
#include "devices/clock.h"
#include "devices/star_sensor_link.h"

namespace sb::acq {

// Why a star list is not a valid sample. Declared in the order of their stored names: the events
// of a position's skipped frames (one per reason) are written in this order.
enum class Rejection {
  FlaggedStar,    // a star touching its window edge or blended (reject_flagged)
  MultipleStars,  // more than one star (require_single_star)
  NoStar,
  Saturated,     // a saturated pixel (reject_saturated)
  SensorStatus,  // a non-zero sensor status word (reject_flagged)
};
// The events' kind.
inline constexpr auto kRejectionNames =
    std::to_array<EnumName<Rejection>>({{Rejection::FlaggedStar, "flagged_star"},
                                        {Rejection::MultipleStars, "multiple_stars"},
                                        {Rejection::NoStar, "no_star"},
                                        {Rejection::Saturated, "saturated"},
                                        {Rejection::SensorStatus, "sensor_status"}});
static_assert(listsEveryEnumerator(kRejectionNames));
std::string_view toString(Rejection rejection);
std::optional<Rejection> rejectionFromString(std::string_view text);

// Why a star list is not a valid sample under the policy; nullopt when it is one.
std::optional<Rejection> rejectionReason(const devices::StarList& list, const ValidationPolicy& policy);

// Where a frame's exposure began on the host time line: from the link's clock estimate when it is
// valid (toHost(mid - exposure / 2)), else conservatively from its arrival (arrival - exposure -
// latencyBound: the exposure cannot have begun later than that).
devices::Nanos exposureStartHost(const devices::StarList& list, devices::Nanos arrivedAt,
                                 const devices::SensorClockEstimate& estimate,
                                 std::chrono::milliseconds latencyBound);

// A valid star list as the store keeps it: its first star, the frame's times and status.
db::SampleRecord toSampleRecord(const devices::StarList& list, devices::Nanos arrivedAt, std::int64_t index);

// Adaptive settling's score of the last 2 x windowFrames centroids of `frames` against the
// per-frame noise (pure; docs/runner.md, "Adaptive settling"): the larger, over both axes, of
// |mean(newer half) - mean(older half)| / (driftFraction x noisePx) and
// variance(all 2W about their mean) / (maxVarianceRatio x noisePx^2). At most 1 passes; nullopt
// while fewer than 2W frames are given or the noise is not positive.
std::optional<double> settleScore(std::span<const db::SampleRecord> frames, const AdaptiveSettling& test,
                                  double noisePx);

// What the runner asks of an adaptive settle at one position.
struct SettleRequest {
  AdaptiveSettling test;
  devices::Nanos inPosition{0};   // the move's "in position" (dwell done): the wait counts from here
  std::optional<double> noisePx;  // per-frame noise; absent: wait the cap, then sample
  // Frames from the passing window's first not kept as samples: 0 keeps the whole window, 2W
  // starts after it, more skips frames after it too (the runner's SettleLeadLearner). At least
  // 2W when test.keepTestFrames is false.
  int leadFrames = 0;
};

struct SamplerSettings {
  ValidationPolicy validation;
  bool discardEarlyExposures = true;
  std::chrono::milliseconds starListLatencyBound{5};  // see exposureStartHost()
  devices::Nanos frameTimeout{std::chrono::seconds(1)};
  devices::Nanos stopPollInterval{std::chrono::milliseconds(100)};
  bool storeWindows = true;
  bool storeHealth = true;
  const std::atomic<bool>* stopNow = nullptr;  // not owned; null: no stop-now
};

class PositionSampler {
 public:
  // Borrows the link and the clock its frames are stamped with.
  PositionSampler(devices::StarSensorLink& link, devices::Clock& clock, SamplerSettings settings);

  // Drops what the link has buffered, then reads frames until `batch` holds `wanted` samples (with
  // their windows and the health frames that came between). Frames whose exposure began before
  // `cut` are discarded. A fault when the frame bound, the frame timeout or a stop-now comes
  // first; `where` ("<sequence> position <n>") names the position in its message.
  tl::expected<void, Fault> collect(int wanted, devices::Nanos cut, std::string_view where,
                                    db::PositionBatch& batch);
  // Adaptive settling: as collect(), but the valid centroids read from `cut` on are judged by
  // settleScore(); the position's samples start request.leadFrames valid frames after the first
  // passing test's 2W began (their windows kept), or after the cap (request.test.maxSettle from
  // request.inPosition) when none passed. The frames looked at before do not count towards the
  // frame bound.
  tl::expected<db::SettleDecisionRecord, Fault> collectSettled(int wanted, devices::Nanos cut,
                                                               const SettleRequest& request,
                                                               std::string_view where,
                                                               db::PositionBatch& batch);

  // The last collectSettled()'s valid frames from its passing window's first on that were not
  // kept (leadFrames of them at most); empty after a cap.
  std::span<const db::SampleRecord> droppedLead() const { return droppedLead_; }

  // Frames skipped since reset(), per reason, and discarded as early.
  const std::map<Rejection, int>& rejections() const { return rejections_; }
  int rejectedCount() const;
  int discardedEarly() const { return discardedEarly_; }
  void reset();

 private:
  bool stopNowRequested() const;
  // The read loop of collect(): until `done` says the batch is complete.
  template <class Done>
  tl::expected<void, Fault> readFrames(int wanted, devices::Nanos cut, std::string_view where,
                                       db::PositionBatch& batch, Done done);
  // Windows follow their star list: keeps the one of the sample just accepted.
  void keepWindow(const devices::StarWindow& window, db::PositionBatch& batch) const;
  void take(const devices::ReceivedFrame& received, devices::Nanos cut, db::PositionBatch& batch);

  devices::StarSensorLink& link_;
  devices::Clock& clock_;
  SamplerSettings settings_;
  std::map<Rejection, int> rejections_;
  int discardedEarly_ = 0;
  int starLists_ = 0;  // of the current collect()
  std::vector<db::SampleRecord> droppedLead_;
};

}  // namespace sb::acq
