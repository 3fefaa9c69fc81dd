#pragma once
// The analysis of one whole session (the paper's sections 4 and 5) as one pure function of plain
// records, or fed a sequence at a time (SessionAnalyser): what the end of `run`, `analyse` on a
// stored session and reports all call.
//
// analysis/ never sees acquisition's procedure types: each sequence carries a plain analysis tag
// (analysis_kind below) that acquisition's procedure types name, and the procedure's own name for
// display. db/ reads the records, acquisition labels them from the stored campaign (roles, tags),
// bench/ prints and stores what comes back.
//
// Failure policy: an error only for bad options or malformed records (a non-finite angle or
// centroid, a negative std); everything about the data (an aborted session, a scan shorter than a
// pixel, a grid with missing positions, a fit that cannot be trusted, no photometry for the bound)
// is a NotComputed entry naming what and why, and the other results stand. Nothing is ever NaN.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/calibration.h"
#include "analysis/field_table.h"
#include "analysis/fit_validation.h"
#include "analysis/optics.h"
#include "analysis/random_error_bound.h"
#include "analysis/result.h"
#include "analysis/scurve.h"
#include "analysis/sine_fit.h"
#include "analysis/star_accuracy.h"

namespace sb::analysis {

// What a sequence asks of the analysis.
namespace analysis_kind {
inline constexpr std::string_view kSCurve = "scurve";             // extraction, fit, compensation, Table 2
inline constexpr std::string_view kRandomError = "random_error";  // mean per-position std, bound
inline constexpr std::string_view kSCurve2d =
    "scurve_2d";                                   // scans at several sub-pixel phases of the other axis
inline constexpr std::string_view kGrid = "grid";  // random error and the calibration
inline constexpr std::string_view kNone = "none";  // `analyse = false` in the campaign
}  // namespace analysis_kind

enum class PositionRole {
  Measurement,  // a position of the procedure
  Reference,    // a revisit of the campaign's reference position (drift)
};

// Mean and sample std (n - 1) of a position's accepted centroids.
struct PositionStats {
  double meanXPx = 0.0;
  double meanYPx = 0.0;
  double stdXPx = 0.0;
  double stdYPx = 0.0;
  std::size_t count = 0;  // 0: the position produced no centroid (failed, or never measured)
};

struct PositionRecord {
  std::int64_t ordinal = 0;  // the plan's position ordinal within its sequence
  PositionRole role = PositionRole::Measurement;
  double outerDeg = 0.0;  // commanded angles
  double innerDeg = 0.0;
  double timeS = 0.0;  // start of the position, seconds since the session's first position
  PositionStats stats;
};

struct SequenceRecord {
  std::int64_t ordinal = 0;
  std::string name;       // the procedure's name in the campaign ("center-x", "field-x-2")
  std::string procedure;  // the procedure's type in the campaign ("scurve", "scurve_field", "grid")
  std::string analysis;   // an analysis_kind tag
  std::optional<ScanAxis> scannedAxis;  // S-curve sequences: the turntable axis that moves
  std::size_t plannedPositions = 0;     // measurement positions the plan has for this sequence
  // Every planned position the session reached, in ordinal order, reference revisits included;
  // a position that failed has count 0. Positions never reached are absent.
  std::vector<PositionRecord> positions;
};

struct SessionRecords {
  std::int64_t session = 0;
  bool completed = true;   // false: an aborted / interrupted session (results are partial)
  BenchGeometry geometry;  // the bench's optics as the stored bench file gives them
  // The image's absolute offset along x / y from the geometry's image point, known only where the
  // truth is known (a simulated sensor rendered with this geometry: 0). Without it the phase of the
  // paper's eq. 16 (referred to the true position) is not computed.
  std::optional<double> knownOffsetXPx;
  std::optional<double> knownOffsetYPx;
  // The sensor's photometry for the Cramér-Rao bound (simulated sensor, or the bench file's
  // optional [sensor] photometric keys); absent: the bound is not computed.
  std::optional<PhotometricParams> photometry;
  std::string photometrySource;   // "simulated sensor", "bench file [sensor]"
  std::string photometryMissing;  // without photometry: why (the bound's NotComputed reason)
  std::vector<SequenceRecord> sequences;
};

struct SessionAnalysisOptions {
  TruthMethod method = TruthMethod::Optics;
  int harmonics = 0;  // 0: the sine model (eq. 16); K >= 1: also K harmonics, used for compensation
  int folds = 2;      // out-of-sample check of the fit (k-fold over alternate positions), >= 2
  // A model from elsewhere (`--model`): replaces the centre models of Table 2 and of the
  // calibration's "after", and every scan is also compensated with it.
  std::optional<ScurveModels> givenModel;
  // Subtract the drift of the reference position (interpolated in time between revisits) from
  // every centroid before the analysis.
  bool driftCorrected = false;
  // Start values and held values of the calibration; nominal is taken from the records' geometry
  // when calibrationNominalFromGeometry is true.
  CalibrationOptions calibration;
  bool calibrationNominalFromGeometry = true;

  Status validate() const;
};

// One position of an analysed scan: what the store keeps so that a report needs nothing else.
struct ScurvePointResult {
  std::int64_t ordinal = 0;
  double commandedDeg = 0.0;
  double truePx = 0.0;        // estimated true image position along the scanned image axis
  double trueSubPixel = 0.0;  // frac(truePx), [0, 1)
  double measuredPx = 0.0;
  double errorPx = 0.0;                                // S-curve error: measured - true
  double fittedPx = 0.0;                               // the session's model at truePx
  double compensatedErrorPx = 0.0;                     // compensated with the session's model - true
  std::optional<double> compensatedGivenModelErrorPx;  // with --model
};

// Not "ScurveResult": scurve_simulation.h has that name in this namespace (`model scurve`), and two
// classes of one name break the one-definition rule as soon as one program links both.
struct ScurveScanResult {
  std::int64_t ordinal = 0;
  std::string name;
  std::string procedure;
  ScanAxis scannedAxis = ScanAxis::Outer;  // Outer: the image x axis; Inner: y
  std::size_t positions = 0;
  double outerDeg = 0.0;  // commanded angles at the first position
  double innerDeg = 0.0;
  double fieldAngleDeg = 0.0;  // off-boresight angle of the middle position
  double scalePxPerDeg = 0.0;
  double spanPx = 0.0;
  double peakToPeakPx = 0.0;
  // The sine fit, phase referred to the estimated true position (scurve.h: phi - 2 pi B).
  SineFit sine;
  // The phase in the form of eq. 16 (referred to the true position, with B); absent without a
  // known offset (a NotComputed entry says so).
  std::optional<double> phaseEq16Rad;
  std::optional<double> offsetEq16Px;
  std::optional<HarmonicFit> harmonic;  // with harmonics >= 1
  std::optional<OutOfSampleCheck> outOfSample;
  HarmonicModel model;  // the model compensation uses (the harmonic one when fitted)
  double stdBeforePx = 0.0;
  std::optional<double> stdAfterPx;  // absent when the model cannot be inverted (NotComputed)
  std::optional<double> improvementPct;
  std::optional<double> stdAfterGivenModelPx;  // with --model
  std::optional<double> improvementGivenModelPct;
  bool fitUsable = true;
  std::string fitNote;  // what the phase is referred to
  std::vector<ScurvePointResult> points;
};

struct RandomErrorResult {
  std::int64_t ordinal = 0;
  std::string name;
  std::string procedure;
  std::size_t positions = 0;  // positions with two or more centroids
  double xPx = 0.0;           // mean over positions of the per-position std
  double yPx = 0.0;
  std::optional<RandomErrorVsBound> bound;  // absent without photometry (NotComputed)
};

// The reference position's centroid over the session, from its revisits.
struct DriftPoint {
  double timeS = 0.0;
  double xPx = 0.0;
  double yPx = 0.0;
};
struct DriftReport {
  double outerDeg = 0.0;  // the reference position
  double innerDeg = 0.0;
  std::vector<DriftPoint> points;  // every revisit with centroids, in time order
  double rangeXPx = 0.0;           // max - min
  double rangeYPx = 0.0;
  double slopeXPxPerHour = 0.0;  // least-squares line
  double slopeYPxPerHour = 0.0;
  // Whether the drift matters for the fits: the largest drift within one scan's duration
  // compared with the smallest fitted S-curve amplitude (matters when above 10 % of it).
  bool matters = false;
  std::string assessment;  // one sentence with the figures
};

// The x S-curve against the y sub-pixel phase (or y against x): one scan_2d procedure's scans,
// each compensated with its own model and with the first scan's. The paper's one-dimensional
// model holds at a phase where the first scan's model keeps at least 80 % of the scan's own
// improvement.
struct Scurve2dRow {
  std::string name;
  double crossDeg = 0.0;       // the other axis' commanded angle
  double crossSubPixel = 0.0;  // frac of the scan's mean centroid along the other image axis, [0, 1)
  double amplitudePx = 0.0;    // the scan's own sine fit
  double phaseRad = 0.0;
  double stdBeforePx = 0.0;
  double stdAfterOwnModelPx = 0.0;
  double improvementOwnModelPct = 0.0;
  double stdAfterFirstModelPx = 0.0;  // compensated with the first scan's model
  double improvementFirstModelPct = 0.0;
  bool oneDimensionalHolds = false;
};
struct Scurve2dResult {
  std::string name;  // the procedure's name (its scans are "<name>@cross<k>")
  ScanAxis scannedAxis = ScanAxis::Outer;
  std::vector<Scurve2dRow> rows;  // in scan order
  double amplitudeMinPx = 0.0;
  double amplitudeMaxPx = 0.0;
  double phaseSpreadRad = 0.0;  // largest |phase - first scan's phase|, wrapped to [0, pi]
  std::size_t holds = 0;        // rows where the one-dimensional model holds
  std::string assessment;       // one sentence with the figures
};

struct CalibrationOutcome {
  std::int64_t ordinal = 0;  // the grid sequence
  std::string name;
  CalibrationBeforeAfter result;
  // Where the "after" models come from ("centre scans center-x, center-y", "--model"); empty without "after".
  std::string modelSource;
  // The grid positions calibrated, in the order of the calibration's residuals and accuracies.
  std::vector<PositionRecord> positions;
};

struct SessionAnalysis {
  std::vector<ScurveScanResult> scurves;          // in sequence order
  std::optional<FieldTable> fieldTable;           // when the session has scans off the centre
  std::vector<Scurve2dResult> scurve2d;           // one per scurve_2d procedure
  std::vector<RandomErrorResult> randomErrors;    // random-positions and grid sequences
  std::optional<CalibrationOutcome> calibration;  // the first grid sequence
  std::optional<DriftReport> drift;               // when the session revisited a reference
  std::vector<NotComputed> notComputed;
  // The centre scans' models (the first scan along each image axis starting at outer = inner = 0),
  // for `model export`; absent when the session lacks either.
  std::optional<ScurveModels> centreModels;
  std::string centreModelNames;  // "center-x, center-y"
};

Result<SessionAnalysis> analyseSession(const SessionRecords& records,
                                       const SessionAnalysisOptions& options = {});

// The same analysis a sequence at a time, for a session too big to hold at once (`starbench
// analyse` reads and analyses one sequence at a time): create() with the session's facts, add()
// each sequence in the records' order, then finish(). analyseSession() is this over its records,
// so both give the same results to the bit.
//
// Between sequences it keeps per sequence only what the end needs: each scan's result (the fit
// and figures; its per-position points unless a sink takes them), Table 2's rows, the random
// errors, the reference revisits, the first grid's positions and the scans of the scurve_2d
// procedure being measured. Table 2 compensates each scan with its axis' centre model: a scan
// added before its axis' centre scan (a campaign measuring the field before the centre; the
// paper's campaigns measure it first) is kept until that centre scan comes, or finish(); with a
// given model (--model) none waits. docs/architecture.md, "The analysis of a stored session".
class SessionAnalyser {
 public:
  // Takes each analysed scan as add() makes it, points included; the result then keeps the scan
  // without its points. An error stops the analysis and is add()'s.
  using ScanSink = std::function<Status(const ScurveScanResult& scan)>;

  // `facts`: the session's records; their sequences are not read (add() gives them). The drift
  // correction (options.driftCorrected) needs the reference revisits before the first sequence:
  // `referenceRevisits`, the session's reference positions (role Reference) in the order its
  // sequences list them; without the correction they are taken from the sequences as they come.
  // Errors: bad options (as analyseSession).
  static Result<SessionAnalyser> create(SessionRecords facts, const SessionAnalysisOptions& options = {},
                                        std::vector<PositionRecord> referenceRevisits = {},
                                        ScanSink sink = {});
  SessionAnalyser(SessionAnalyser&&) noexcept;
  SessionAnalyser& operator=(SessionAnalyser&&) noexcept;
  ~SessionAnalyser();

  // Errors: a malformed record (analyseSession's message), the sink's; after one, finish() fails.
  Status add(const SequenceRecord& sequence);
  Result<SessionAnalysis> finish();

 private:
  struct State;
  explicit SessionAnalyser(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace sb::analysis
