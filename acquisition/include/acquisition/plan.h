#pragma once
// A campaign expanded into the flat, deterministic list the runner walks: sequences (one S-curve,
// one set of random positions, one grid) each with its positions in order. The same campaign and
// bench always give the same plan, bit for bit (random positions come from the procedure's seed).

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/bench_config.h"
#include "acquisition/campaign_config.h"
#include "analysis/result.h"
#include "devices/turntable.h"

namespace sb::acq {

enum class PositionRole {
  Measurement,  // a point of the procedure
  Reference,    // a revisit of the campaign's reference position, to measure drift
};

struct PlannedPosition {
  int ordinal = 0;  // 0-based, within the sequence, counting reference revisits too
  PositionRole role = PositionRole::Measurement;
  int pointIndex = 0;  // Measurement: index in the procedure's scan (0 .. count-1); Reference: revisit number
  double outerDeg = 0.0;  // commanded, on the turntable resolution's grid
  double innerDeg = 0.0;
  // Where to move first so the final move arrives from the procedure's approach side
  // (absent: move straight to the target). See approachNeeded().
  std::optional<double> approachOuterDeg;
  std::optional<double> approachInnerDeg;
  int samples = 20;
};

struct PlannedSequence {
  int index = 0;           // 0-based over the plan
  int procedureIndex = 0;  // 0-based index into CampaignConfig::procedures
  std::string name;        // procedure name, plus "@<field>deg" for scurve_field
  std::string kind;        // the procedure's kind, as the campaign file names it ("scurve", ...)
  std::string analysis;    // the analysis tag of the procedure (procedure.h), "none" if not analysed
  std::optional<devices::Axis> scannedAxis;  // S-curves only
  std::string parametersJson;                // the procedure's parameters, for the store
  std::vector<PlannedPosition> positions;

  int measurementCount() const;
  int referenceCount() const;
};

struct Plan {
  CampaignConfig campaign;
  std::vector<PlannedSequence> sequences;

  int positionCount() const;  // all, reference revisits included
  int measurementCount() const;
  int referenceCount() const;
  long long sampleCount() const;  // valid samples to collect
};

// Expands and re-checks every commanded and approach angle against the bench's limits.
Result<Plan> expandPlan(const CampaignConfig& campaign, const BenchConfig& bench);

// The same sequences as expandPlan's, in order and numbered alike, each handed to `visit` when it
// is complete and then dropped, so that at most one sequence's positions exist at a time. Without
// expandPlan's checks against the bench: for reading back a stored campaign (which was checked
// when it ran), where a session of 50,000 positions should not be expanded whole.
Status forEachPlannedSequence(const CampaignConfig& campaign,
                              const std::function<void(const PlannedSequence&)>& visit);

// Whether a move from `fromDeg` straight to `targetDeg` would arrive from the wrong side, so the
// runner must pass through `approachDeg` first. (Consecutive S-curve steps in the approach
// direction need no detour.) When the side the turntable came from is unknown (the first move of
// a run, after a fault or a manual move), always make the detour.
bool approachNeeded(double fromDeg, double targetDeg, double approachDeg);

// Time of a point-to-point move of `distanceDeg` under a trapezoidal (or, for short moves,
// triangular) velocity profile with the profile's rate and acceleration. Dwell not included.
std::chrono::duration<double> trapezoidMoveTime(double distanceDeg, const devices::MotionProfile& profile);

struct DurationEstimate {
  using Seconds = std::chrono::duration<double>;
  Seconds moving{0};         // trapezoid moves (both axes together: the slower one counts)
  Seconds dwell{0};          // controller's in-position dwell after each move
  Seconds settling{0};       // the campaign's extra settle after each position is reached
  Seconds sampling{0};       // frames at the sensor's frame rate
  Seconds starSimulator{0};  // star simulator settling after lamp on / magnitude / band
  int moves = 0;             // point-to-point moves, approach detours included
  Seconds total() const { return moving + dwell + settling + sampling + starSimulator; }
};

// A model, not a promise: assumes the turntable starts at (0, 0) having come from an unknown side
// (the first position with an approach makes its detour), every frame valid and no retry.
// Sampling per position: (samples + 1) frame periods when early exposures are discarded (the
// exposure in progress at the settle instant is lost), else samples periods.
// Adaptive settling (SettleMode::Adaptive) is estimated as the test passing at its first chance:
// its 2 x window_frames frames become samples, so a position costs only the frames it needs beyond
// its samples; the run's first position (no noise estimate yet) waits max_settle_ms.
DurationEstimate estimateDuration(const Plan& plan, const BenchConfig& bench);
// The same plan under another settling policy (--dry-run shows both modes).
DurationEstimate estimateDuration(const Plan& plan, const BenchConfig& bench, const SettlingPolicy& settling);

// A plan estimated beyond this is valid but probably not what was meant (a count or a sample
// number off by orders of magnitude): a warning at validation and in --dry-run.
inline constexpr std::chrono::hours kLongPlanWarning{24 * 7};

// Warnings about a valid plan, one sentence each (none for an ordinary one).
std::vector<std::string> planWarnings(const Plan& plan, const BenchConfig& bench);

// The --dry-run text: campaign, bench, each procedure with its positions and samples, reference
// revisits, totals and the estimated duration.
std::string describePlan(const Plan& plan, const BenchConfig& bench);

// "1 h 02 min 05 s", "3 min 20 s", "12.5 s"
std::string formatDuration(std::chrono::duration<double> duration);

}  // namespace sb::acq
