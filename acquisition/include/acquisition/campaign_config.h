#pragma once
// The campaign file: what to measure (an ordered list of procedures, procedures.h) and the policies of
// settling, sampling and validation that apply to every position. Validated against the bench's turntable
// limits before anything moves; expanded into positions by plan.h.
// Every key, unit, default and range: docs/configuration.md.

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "acquisition/bench_config.h"
#include "acquisition/procedures.h"
#include "analysis/enum_names.h"
#include "analysis/result.h"
#include "devices/star_simulator.h"
#include "devices/turntable.h"

namespace sb::acq {

enum class FinalLamp { Off, On, Unchanged };
inline constexpr auto kFinalLampNames = std::to_array<EnumName<FinalLamp>>(
    {{FinalLamp::Off, "off"}, {FinalLamp::On, "on"}, {FinalLamp::Unchanged, "unchanged"}});
static_assert(listsEveryEnumerator(kFinalLampNames));
std::string_view toString(FinalLamp lamp);

enum class SettleMode {
  Fixed,     // wait extra_settle_ms after "in position", then sample (the paper's way, the default)
  Adaptive,  // read frames after "in position" and sample once the centroid stream has settled
};
inline constexpr auto kSettleModeNames =
    std::to_array<EnumName<SettleMode>>({{SettleMode::Fixed, "fixed"}, {SettleMode::Adaptive, "adaptive"}});
static_assert(listsEveryEnumerator(kSettleModeNames));
std::string_view toString(SettleMode mode);

// Adaptive settling's test (docs/runner.md, "Adaptive settling"): over the last 2 x windowFrames
// valid centroids, the mean of the newer half may differ from the older half's by at most
// driftFraction x the per-frame noise, and their spread about the mean may be at most
// maxVarianceRatio x the noise's variance, on both axes. The per-frame noise is the median sample
// std of the later half of the run's recent positions' samples (noisePositions of them). When the test
// passes, those 2 x windowFrames frames are the position's first samples (but those the runner
// finds still ringing, settle_lead.h); at maxSettle after "in position" the position is sampled
// anyway and flagged ("capped"). The limits are loose on purpose: a strict test selects frames
// that agree, which biases the samples' spread low (docs/figures.md, "What the test cannot see").
struct AdaptiveSettling {
  int windowFrames = 3;           // 2 .. 50
  double driftFraction = 2.0;     // 0.05 .. 5
  double maxVarianceRatio = 5.0;  // 1.1 .. 100
  int noisePositions = 10;        // 1 .. 1000
  std::chrono::milliseconds maxSettle{3000};
  // The 2W frames that passed become the position's first samples (no frame spent on the test when
  // the image was still). They were chosen for agreeing with each other, which makes the samples'
  // spread slightly small (about 1 % for a right noise estimate, 2 % for one 20 % low): false
  // starts the samples with the frame after them, at 2W frames a position (docs/runner.md).
  bool keepTestFrames = true;
  friend bool operator==(const AdaptiveSettling&, const AdaptiveSettling&) = default;
};

struct SettlingPolicy {
  SettleMode mode = SettleMode::Fixed;
  std::chrono::milliseconds extraSettle{500};  // fixed mode: after "in position", before the first frame
  AdaptiveSettling adaptive;
  bool waitStarStable = true;  // poll the star simulator's "output stable"
  std::chrono::milliseconds starStableTimeout{5000};
  bool discardEarlyExposures = true;  // drop frames whose exposure began before the settle instant
};

struct ValidationPolicy {
  bool requireSingleStar = true;   // exactly one star in the list
  bool rejectSaturated = true;     // no saturated pixel (star flag bit 0)
  bool rejectFlagged = true;       // no window-edge / blended flag, no sensor status bit
  int maxFramesPerPosition = 100;  // frames read at one attempt before giving up on it
  int maxAttemptsPerPosition = 3;  // re-approach and retry a position this often at most
};

// The reference is always approached from below on both axes by this much, so every revisit is
// mechanically the same move whatever the procedures around it do.
inline constexpr double kReferenceOvershootDeg = 0.01;

struct ReferencePosition {
  double outerDeg = 0.0;
  double innerDeg = 0.0;
  int everyPositions = 50;  // revisit after every N measurement positions
  int samples = 20;
};

struct CampaignConfig {
  std::string name;
  std::string operatorName;
  std::string notes;
  double starMagnitude = 4.0;            // -1 .. 8
  devices::SpectralBand band{560, 820};  // 400 .. 1000 nm, lo < hi
  SettlingPolicy settling;
  int defaultSamples = 20;  // per position, unless a procedure says otherwise
  ValidationPolicy validation;
  std::optional<ReferencePosition> reference;
  FinalLamp finalLamp = FinalLamp::Off;
  std::vector<Procedure> procedures;
};

// Parses and validates a campaign's text against the bench (turntable limits and resolution).
// All issues of the file are reported together in one Errc::Config error.
Result<CampaignConfig> parseCampaignConfig(std::string_view text, std::string_view fileName,
                                           const BenchConfig& bench);
Result<CampaignConfig> loadCampaignConfig(const std::filesystem::path& path, const BenchConfig& bench);

}  // namespace sb::acq
