#pragma once
// The compensation model as a file that leaves the program: what `model export` writes, what
// `analyse --model` reads, and what goes into a sensor's on-board software. The format is
// documented, key by key, in docs/model-file.md; this header is its C++ side.
//
// The model of each image axis is the one of analysis/sine_fit.h, error as a function of the TRUE
// position x (px, pixel centres at integers):
//     delta(x) = B + sum_k a_k cos(2 pi k x) + b_k sin(2 pi k x),   k = 1..K
// and a measured centroid xm = x + delta(x) is compensated by solving x = xm - delta(x)
// (analysis/compensation.h). The file carries a_k, b_k and B exactly (shortest round-trip
// decimal), amplitude and phase beside them for people, and what the model is valid for.
//
// Everything here is pure except readModelFile and writeModelFile. Every error in a file's
// content names the file (the origin) and the JSON pointer of the offending key:
//     model.json: /x/harmonics/2/cos_px: must be a finite number

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/calibration.h"
#include "analysis/result.h"
#include "analysis/scurve.h"
#include "analysis/sine_fit.h"
#include "analysis/star_accuracy.h"

namespace sb::db {

inline constexpr std::string_view kModelFileFormat = "starbench-compensation-model";
// The version this program writes and the newest it reads (docs/model-file.md, "Versioning").
inline constexpr int kModelFileVersion = 1;

// Sine: exactly one harmonic (the paper's eq. 16 in coefficient form); Harmonics: 1..kMaxHarmonics.
enum class ModelKind { Sine, Harmonics };

// What the phases (and B) are referred to, the two conventions of analysis/scurve.h:
// EstimatedPosition: the true position as the analysis estimated it, whose offset absorbs the
// S-curve's own B (phi_fit = phi - 2 pi B; what a lab bench gives). TruePosition: the absolute
// true position (eq. 16, B included; only where the offset is known, e.g. the simulated bench).
enum class PhaseReference { EstimatedPosition, TruePosition };

struct HarmonicStandardError {
  double amplitudePx = 0.0;
  double phaseRad = 0.0;
  friend bool operator==(const HarmonicStandardError&, const HarmonicStandardError&) = default;
};

struct AxisCompensationModel {
  ModelKind kind = ModelKind::Sine;
  analysis::HarmonicModel model;  // B, a_k, b_k
  std::optional<double> offsetSePx;
  std::vector<HarmonicStandardError> harmonicSe;  // empty (unknown), or one per harmonic
  std::string sourceSequence;                     // the scan it was fitted on; empty: not stated

  friend bool operator==(const AxisCompensationModel& a, const AxisCompensationModel& b);
};

struct AngleRangeDeg {
  double minDeg = 0.0;
  double maxDeg = 0.0;
  friend bool operator==(const AngleRangeDeg&, const AngleRangeDeg&) = default;
};

// Where in the field the model holds: turntable angle ranges, a field angle from the boresight, or
// both (at least one).
struct FieldRegion {
  std::optional<AngleRangeDeg> outerDeg;
  std::optional<AngleRangeDeg> innerDeg;
  std::optional<double> maxFieldAngleDeg;
  friend bool operator==(const FieldRegion&, const FieldRegion&) = default;
};

struct ModelValidity {
  std::string sensorModel;
  std::string sensorSerial;
  FieldRegion field;
  double starMagnitude = 0.0;
  double bandMinNm = 0.0;  // the star simulator's band
  double bandMaxNm = 0.0;
  friend bool operator==(const ModelValidity&, const ModelValidity&) = default;
};

struct ModelSource {
  std::int64_t session = 0;
  std::string sessionUuid;     // empty: not stated
  std::string campaignSha256;  // the stored session's campaign and bench file hashes
  std::string benchSha256;
  std::string createdUtc;  // ISO-8601 UTC, "2025-03-14T09:26:53Z" or with fractional seconds
  std::string programVersion;
  friend bool operator==(const ModelSource&, const ModelSource&) = default;
};

struct ModelAnalysisOptions {
  analysis::TruthMethod method = analysis::TruthMethod::Optics;
  int harmonics = 0;  // 0: sine fit; K: K-harmonic fit (as SessionAnalysisOptions::harmonics)
  friend bool operator==(const ModelAnalysisOptions&, const ModelAnalysisOptions&) = default;
};

struct CalibrationParameter {
  double value = 0.0;
  std::optional<double> standardError;  // absent: held at its value, not fitted
  friend bool operator==(const CalibrationParameter&, const CalibrationParameter&) = default;
};

// The section 5 calibration, in the geometry of analysis/optics.h; parameters in CalibParam order.
struct ModelCalibration {
  std::array<CalibrationParameter, analysis::kCalibParamCount> parameters{};
  std::string sourceSequence;  // the grid; empty: not stated
  std::optional<double> rmsResidualPx;
  std::optional<analysis::AngleComponents> accuracyBeforeArcsec;  // single-star accuracy, RMS
  std::optional<analysis::AngleComponents> accuracyAfterArcsec;

  const CalibrationParameter& operator[](analysis::CalibParam p) const {
    return parameters[static_cast<std::size_t>(p)];
  }
  friend bool operator==(const ModelCalibration& a, const ModelCalibration& b);
};

struct CompensationModelFile {
  PhaseReference phaseReference = PhaseReference::EstimatedPosition;
  AxisCompensationModel x;
  AxisCompensationModel y;
  ModelValidity validFor;
  ModelSource source;
  ModelAnalysisOptions analysis;
  std::optional<ModelCalibration> calibration;
  std::string notes;  // free text; empty: none
  friend bool operator==(const CompensationModelFile&, const CompensationModelFile&) = default;
};

// From the fits: coefficients and their standard errors.
AxisCompensationModel axisModelFromSine(const analysis::SineFit& fit, std::string sourceSequence = {});
AxisCompensationModel axisModelFromHarmonics(const analysis::HarmonicFit& fit,
                                             std::string sourceSequence = {});
// Fitted parameters with their standard errors, held ones without; residual and accuracies as given.
ModelCalibration modelCalibrationFrom(const analysis::CalibrationResult& result,
                                      std::string sourceSequence = {});
// The x and y models, as SessionAnalysisOptions::givenModel takes them.
analysis::ScurveModels scurveModels(const CompensationModelFile& file);

// Pretty (two-space indent), keys in the documented order, one trailing newline; doubles in the
// shortest form that reads back to the same bits. Does not validate: writeModelFile does.
std::string toJson(const CompensationModelFile& model);

// origin names the text in errors (the file's path). Errc::Config for every content error.
Result<CompensationModelFile> parseModelFile(std::string_view text, std::string_view origin);

// Validates (the text must parse back), then replaces `path` atomically: a temporary file beside
// it (never through a link), flushed to disk, renamed over the old one. A symbolic link at `path`
// is replaced, not followed.
Status writeModelFile(const std::filesystem::path& path, const CompensationModelFile& model);
// Errc::NotFound for a missing file, Errc::Io for one that cannot be read or is too large.
Result<CompensationModelFile> readModelFile(const std::filesystem::path& path);

// Whether the model was made for this sensor: an error naming both sensors when the model or the
// serial number differ (the caller may offer to apply it anyway).
Status checkModelApplies(const CompensationModelFile& model, std::string_view sensorModel,
                         std::string_view sensorSerial);

}  // namespace sb::db
