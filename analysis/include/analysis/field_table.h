#pragma once
// The paper's Table 2: every S-curve scan across the field compensated with the field-centre model
// and with its own, as a pure function of plain records.
//
// Per image axis, the centre scan is the first scan along that axis whose first position is at
// outer = inner = 0 (the paper's centre scans start at 0.00000 deg), unless a centre model is given
// (a model file, --model). Each scan is extracted with the optics truth (scurve.h, offset
// estimated per scan, so each phase is referred to the scan's own estimated true position, as the
// paper's "relative increments subtracted" does), fitted (sine, or K harmonics), and compensated
// with both models: std before, after and the improvement. The centre scan is its axis' first row.
// A scan that cannot be analysed (too short, a refused extraction or fit, a model too steep to
// invert) becomes a not-computed entry naming it and why; the other rows stand.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/optics.h"
#include "analysis/result.h"
#include "analysis/scurve.h"
#include "analysis/sine_fit.h"

namespace sb::analysis {

struct ScanRecord {
  std::string name;       // the sequence's name, e.g. "center-x", "field-x-2"
  std::string procedure;  // a plain tag ("scurve", "scurve_field"); carried into the row
  ScanAxis axis = ScanAxis::Outer;
  std::vector<ScanPosition> positions;
};

struct NotComputed {
  std::string what;
  std::string why;
};

struct FieldTableOptions {
  int harmonics = 0;                          // 0: the sine model (the paper's eq. 16); K >= 1: K harmonics
  std::optional<HarmonicModel> centreModelX;  // replaces the centre scan's model along x
  std::optional<HarmonicModel> centreModelY;
};

struct FieldTableRow {
  std::string name;
  std::string procedure;
  ScanAxis axis = ScanAxis::Outer;
  bool centre = false;    // this row's scan provided the centre model
  double outerDeg = 0.0;  // commanded angles at the scan's first position
  double innerDeg = 0.0;
  double fieldAngleDeg = 0.0;  // off-boresight angle of the scan's middle position (the geometry's)
  double stdBeforePx = 0.0;
  std::optional<double> stdAfterCentreModelPx;  // absent without a centre model on this axis
  std::optional<double> improvementCentreModelPct;
  double stdAfterOwnModelPx = 0.0;
  double improvementOwnModelPct = 0.0;
};

struct FieldTable {
  std::vector<FieldTableRow> rows;  // x axis first (centre row first), then y
  std::vector<NotComputed> notComputed;
};

// Errors only for bad options (harmonics out of range, a centre model that is not finite);
// everything about the data is reported in the table.
Result<FieldTable> fieldTable(std::span<const ScanRecord> scans, const BenchGeometry& geometry,
                              const FieldTableOptions& options = {});

// The table a scan at a time, as fieldTable builds it (analysis::SessionAnalyser does, so that a
// session's scans need not be held together): a scan extracted with the optics truth and fitted,
// then its row once the axis' centre model is known.
struct FieldTableScan {
  ScurveExtraction extraction;
  HarmonicModel model;
};
// An error is the scan's "field table row" not-computed reason.
Result<FieldTableScan> analyseFieldTableScan(const ScanRecord& scan, const BenchGeometry& geometry,
                                             int harmonics);
// The scan's row, compensated with its own model and with `centreModel` (none on this axis:
// nullopt); `centre`: the row of the scan that provided the centre model. Each failure appends its
// entry to `notComputed`; without the own model's compensation there is no row.
std::optional<FieldTableRow> fieldTableRow(const ScanRecord& scan, const FieldTableScan& analysed,
                                           const std::optional<HarmonicModel>& centreModel, bool centre,
                                           const BenchGeometry& geometry,
                                           std::vector<NotComputed>& notComputed);
// The entry of an axis without a centre model: its centre scan (nullptr: none) could not be fitted.
NotComputed noCentreModel(ScanAxis axis, const std::string* centreScan);

}  // namespace sb::analysis
