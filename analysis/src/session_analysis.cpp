#include "analysis/session_analysis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <map>
#include <numbers>
#include <string>
#include <utility>

#include "analysis/compensation.h"
#include "analysis/statistics.h"

namespace sb::analysis {

namespace {

// The paper's centre scans start at 0.00000 deg; field_table.h decides "centre" with the same bound.
constexpr double kAtZeroDeg = 1e-9;
// A drift within one scan above this fraction of the smallest S-curve amplitude bends the fitted curve.
constexpr double kDriftMattersFraction = 0.10;
constexpr double kSecondsPerHour = 3600.0;

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

const char* imageAxisName(ScanAxis a) {
  return a == ScanAxis::Outer ? "x" : "y";
}

bool atCentre(double outerDeg, double innerDeg) {
  return std::abs(outerDeg) < kAtZeroDeg && std::abs(innerDeg) < kAtZeroDeg;
}

// ---------------------------------------------------------------------------------------------
// Malformed records: the only data the analysis refuses outright.

Status checkPosition(const SequenceRecord& s, const PositionRecord& p) {
  const auto bad = [&](const std::string& what) {
    return fail(Errc::InvalidArgument, "analyseSession: sequence '" + s.name + "' (ordinal " +
                                           std::to_string(s.ordinal) + "), position " +
                                           std::to_string(p.ordinal) + ": " + what);
  };
  if (!std::isfinite(p.outerDeg) || !std::isfinite(p.innerDeg)) return bad("a non-finite commanded angle");
  if (!std::isfinite(p.timeS)) return bad("a non-finite time");
  // A position without centroids carries no statistics worth checking.
  if (p.stats.count == 0) return {};
  if (!std::isfinite(p.stats.meanXPx) || !std::isfinite(p.stats.meanYPx)) return bad("a non-finite centroid");
  if (!std::isfinite(p.stats.stdXPx) || !std::isfinite(p.stats.stdYPx)) return bad("a non-finite std");
  if (p.stats.stdXPx < 0.0 || p.stats.stdYPx < 0.0) return bad("a negative std");
  return {};
}

Status checkRecords(const SessionRecords& records) {
  for (const SequenceRecord& s : records.sequences)
    for (const PositionRecord& p : s.positions)
      if (auto c = checkPosition(s, p); !c) return c;
  return {};
}

// ---------------------------------------------------------------------------------------------
// The reference position's revisits and the drift they show.

struct Revisits {
  std::vector<DriftPoint> points;  // in time order
  double outerDeg = 0.0;
  double innerDeg = 0.0;
  std::size_t elsewhere = 0;  // revisits at other angles than the first one, left out
};

// `references`: the session's reference revisits in the order its sequences list them.
std::optional<Revisits> referenceRevisits(std::span<const PositionRecord> references) {
  std::vector<const PositionRecord*> refs;
  for (const PositionRecord& p : references)
    if (p.role == PositionRole::Reference && p.stats.count > 0) refs.push_back(&p);
  if (refs.empty()) return std::nullopt;
  std::stable_sort(refs.begin(), refs.end(),
                   [](const PositionRecord* a, const PositionRecord* b) { return a->timeS < b->timeS; });
  Revisits out;
  out.outerDeg = refs.front()->outerDeg;
  out.innerDeg = refs.front()->innerDeg;
  for (const PositionRecord* p : refs) {
    // A campaign has one reference position; a revisit elsewhere would read as a jump of drift.
    if (std::abs(p->outerDeg - out.outerDeg) > kAtZeroDeg ||
        std::abs(p->innerDeg - out.innerDeg) > kAtZeroDeg) {
      ++out.elsewhere;
      continue;
    }
    out.points.push_back(DriftPoint{p->timeS, p->stats.meanXPx, p->stats.meanYPx});
  }
  return out;
}

// The reference's displacement from its first revisit at time t: linear between revisits, held
// constant before the first and after the last.
ImagePoint driftAt(const std::vector<DriftPoint>& points, double timeS) {
  const DriftPoint& origin = points.front();
  const auto after = std::upper_bound(points.begin(), points.end(), timeS,
                                      [](double t, const DriftPoint& p) { return t < p.timeS; });
  if (after == points.begin()) return {0.0, 0.0};
  if (after == points.end()) return {points.back().xPx - origin.xPx, points.back().yPx - origin.yPx};
  const DriftPoint& a = *(after - 1);
  const DriftPoint& b = *after;
  const double w = b.timeS > a.timeS ? (timeS - a.timeS) / (b.timeS - a.timeS) : 1.0;
  return {a.xPx + w * (b.xPx - a.xPx) - origin.xPx, a.yPx + w * (b.yPx - a.yPx) - origin.yPx};
}

// Least-squares slope of value(t) per hour; 0 when the times do not spread.
template <class ValueOf>
double slopePerHour(const std::vector<DriftPoint>& points, ValueOf valueOf) {
  const double n = static_cast<double>(points.size());
  double meanT = 0.0, meanV = 0.0;
  for (const DriftPoint& p : points) {
    meanT += p.timeS / kSecondsPerHour;
    meanV += valueOf(p);
  }
  meanT /= n;
  meanV /= n;
  double stt = 0.0, stv = 0.0;
  for (const DriftPoint& p : points) {
    const double t = p.timeS / kSecondsPerHour - meanT;
    stt += t * t;
    stv += t * (valueOf(p) - meanV);
  }
  return stt > 0.0 ? stv / stt : 0.0;
}

// The sentence and verdict: the slope times the longest scan's duration is the drift a fit sees
// (the range between consecutive revisits would mostly show the revisits' own noise).
void assessDrift(DriftReport& d, double longestScanS, std::optional<double> smallestAmplitudePx) {
  const double spanH = (d.points.back().timeS - d.points.front().timeS) / kSecondsPerHour;
  if (d.points.size() < 2 || !(spanH > 0.0)) {
    d.assessment = "The reference was measured at one time only, so its drift cannot be measured.";
    return;
  }
  const double scanH = longestScanS / kSecondsPerHour;
  const double withinScanPx = std::max(std::abs(d.slopeXPxPerHour), std::abs(d.slopeYPxPerHour)) * scanH;
  std::string s = "Over " + fixed(spanH, 2) + " h the reference moved " + fixed(d.rangeXPx, 4) +
                  " px in x and " + fixed(d.rangeYPx, 4) + " px in y (" + fixed(d.slopeXPxPerHour, 4) +
                  " and " + fixed(d.slopeYPxPerHour, 4) + " px/h), " + fixed(withinScanPx, 4) +
                  " px within the longest scan (" + fixed(scanH, 2) + " h)";
  if (!smallestAmplitudePx) {
    d.assessment = s + "; no S-curve fit to compare it with.";
    return;
  }
  const double limitPx = kDriftMattersFraction * *smallestAmplitudePx;
  d.matters = withinScanPx > limitPx;
  d.assessment = s + (d.matters ? ", above" : ", below") + " 10 % of the smallest S-curve amplitude (" +
                 fixed(limitPx, 4) + " of " + fixed(*smallestAmplitudePx, 4) + " px): it " +
                 (d.matters ? "matters for the fits." : "does not matter for the fits.");
}

DriftReport driftReport(const Revisits& r, double longestScanS, std::optional<double> smallestAmplitudePx) {
  DriftReport d;
  d.outerDeg = r.outerDeg;
  d.innerDeg = r.innerDeg;
  d.points = r.points;
  const auto [minX, maxX] = std::minmax_element(d.points.begin(), d.points.end(),
                                                [](const auto& a, const auto& b) { return a.xPx < b.xPx; });
  const auto [minY, maxY] = std::minmax_element(d.points.begin(), d.points.end(),
                                                [](const auto& a, const auto& b) { return a.yPx < b.yPx; });
  d.rangeXPx = maxX->xPx - minX->xPx;
  d.rangeYPx = maxY->yPx - minY->yPx;
  d.slopeXPxPerHour = slopePerHour(d.points, [](const DriftPoint& p) { return p.xPx; });
  d.slopeYPxPerHour = slopePerHour(d.points, [](const DriftPoint& p) { return p.yPx; });
  assessDrift(d, longestScanS, smallestAmplitudePx);
  return d;
}

// ---------------------------------------------------------------------------------------------
// A sequence's measurement positions as the analysis sees them (drift removed when asked).

std::vector<PositionRecord> measurementPositions(const SequenceRecord& s,
                                                 const std::vector<DriftPoint>* drift) {
  std::vector<PositionRecord> out;
  out.reserve(s.positions.size());
  for (const PositionRecord& p : s.positions) {
    if (p.role != PositionRole::Measurement) continue;
    out.push_back(p);
    if (drift && p.stats.count > 0) {
      const ImagePoint d = driftAt(*drift, p.timeS);
      out.back().stats.meanXPx -= d.xPx;
      out.back().stats.meanYPx -= d.yPx;
    }
  }
  return out;
}

ScanPosition scanPosition(const PositionRecord& p, ScanAxis axis) {
  const bool outer = axis == ScanAxis::Outer;
  return ScanPosition{outer ? p.outerDeg : p.innerDeg, outer ? p.innerDeg : p.outerDeg,
                      outer ? p.stats.meanXPx : p.stats.meanYPx, outer ? p.stats.stdXPx : p.stats.stdYPx,
                      p.stats.count};
}

// ---------------------------------------------------------------------------------------------
// S-curve scans.

struct Context {
  const SessionRecords& records;
  const SessionAnalysisOptions& options;
  SessionAnalysis& out;

  void notComputed(std::string what, std::string why) const {
    out.notComputed.push_back(NotComputed{std::move(what), std::move(why)});
  }
};

Result<ScurveExtraction> extract(std::span<const ScanPosition> scan, ScanAxis axis, const Context& c) {
  switch (c.options.method) {
    case TruthMethod::Optics:
      return extractScurveOptics(scan, axis, c.records.geometry);
    case TruthMethod::LinearFit:
      return extractScurveLinear(scan, axis);
    case TruthMethod::LinearJointFit:
      return extractScurveLinearJoint(scan, axis, std::max(1, c.options.harmonics));
  }
  return fail(Errc::InvalidArgument, "analyseSession: unknown truth method");
}

// The phase and offset of eq. 16 need the true position itself, which only a known absolute offset gives.
void eq16(ScurveScanResult& r, std::span<const ScanPosition> scan, const Context& c) {
  const std::string what = r.name + ": phase of eq. 16";
  if (c.options.method != TruthMethod::Optics) {
    c.notComputed(
        what,
        "the truth is a fitted line, which absorbs the S-curve's offset B; eq. 16 needs the optics' "
        "true position with a known absolute offset");
    return;
  }
  const std::optional<double>& known =
      r.scannedAxis == ScanAxis::Outer ? c.records.knownOffsetXPx : c.records.knownOffsetYPx;
  if (!known) {
    c.notComputed(what,
                  std::string("the absolute image offset along ") + imageAxisName(r.scannedAxis) +
                      " is not known on a lab bench: it cannot be separated from the collimator alignment");
    return;
  }
  auto e = extractScurveOptics(scan, r.scannedAxis, c.records.geometry, *known);
  if (!e) return c.notComputed(what, e.error().message);
  auto fit = fitScurve(*e);
  if (!fit) return c.notComputed(what, fit.error().message);
  r.phaseEq16Rad = fit->sine.model.phaseRad;
  r.offsetEq16Px = fit->sine.model.offsetPx;
}

double middleFieldAngleDeg(std::span<const PositionRecord> present, const BenchGeometry& geometry) {
  const PositionRecord& mid = present[present.size() / 2];
  if (auto p = geometry.imagePoint(mid.outerDeg, mid.innerDeg))
    if (auto f = geometry.fieldAngleDeg(p->xPx, p->yPx)) return *f;
  return 0.0;
}

void compensateWithOwnModel(ScurveScanResult& r, const ScurveExtraction& e, const Context& c) {
  auto own = compensateScurve(e, r.model);
  if (!own) {
    // Without compensation a position keeps its error: what "compensated" would leave of it.
    for (ScurvePointResult& p : r.points) p.compensatedErrorPx = p.errorPx;
    return c.notComputed(r.name + ": compensation", own.error().message);
  }
  r.stdAfterPx = own->stdAfterPx;
  r.improvementPct = own->improvementPercent;
  for (std::size_t i = 0; i < r.points.size(); ++i) r.points[i].compensatedErrorPx = own->residualErrorPx[i];
}

void compensateWithGivenModel(ScurveScanResult& r, const ScurveExtraction& e, const Context& c) {
  if (!c.options.givenModel) return;
  const HarmonicModel& m =
      r.scannedAxis == ScanAxis::Outer ? c.options.givenModel->x : c.options.givenModel->y;
  auto given = compensateScurve(e, m);
  if (!given) return c.notComputed(r.name + ": compensation with the given model", given.error().message);
  r.stdAfterGivenModelPx = given->stdAfterPx;
  r.improvementGivenModelPct = given->improvementPercent;
  for (std::size_t i = 0; i < r.points.size(); ++i)
    r.points[i].compensatedGivenModelErrorPx = given->residualErrorPx[i];
}

std::optional<ScurveScanResult> analyseScan(const SequenceRecord& s, ScanAxis axis,
                                            std::span<const PositionRecord> present,
                                            std::span<const ScanPosition> scan, const Context& c) {
  auto e = extract(scan, axis, c);
  Result<ScurveFit> fit = fail(Errc::NotUsable, e ? e->reason : e.error().message);
  if (e && e->usable) fit = fitScurve(*e, ScurveFitOptions{c.options.harmonics, false});
  if (!fit) {
    c.notComputed(s.name, fit.error().message);
    return std::nullopt;
  }

  ScurveScanResult r;
  r.ordinal = s.ordinal;
  r.name = s.name;
  r.procedure = s.procedure;
  r.scannedAxis = axis;
  r.positions = scan.size();
  r.outerDeg = present.front().outerDeg;
  r.innerDeg = present.front().innerDeg;
  r.fieldAngleDeg = middleFieldAngleDeg(present, c.records.geometry);
  r.scalePxPerDeg = e->scalePxPerDeg;
  r.spanPx = e->spanPx;
  r.peakToPeakPx = e->errorPeakToPeakPx;
  r.sine = fit->sine;
  r.harmonic = fit->harmonic;
  r.model = fit->model();
  r.fitUsable = fit->usable;
  r.fitNote = fit->note;
  if (!fit->usable) c.notComputed(s.name + ": fit", fit->reason);
  r.stdBeforePx = e->errorStdPx;

  auto check = outOfSampleResidual(*e, std::max(1, c.options.harmonics), c.options.folds);
  if (check)
    r.outOfSample = *check;
  else
    c.notComputed(s.name + ": out-of-sample check", check.error().message);

  r.points.reserve(e->points.size());
  for (std::size_t i = 0; i < e->points.size(); ++i) {
    const ScurvePoint& p = e->points[i];
    ScurvePointResult q;
    q.ordinal = present[i].ordinal;
    q.commandedDeg = p.commandedDeg;
    q.truePx = p.truePx;
    q.trueSubPixel = p.truePx - std::floor(p.truePx);
    q.measuredPx = p.measuredPx;
    q.errorPx = p.errorPx;
    q.fittedPx = r.model.valueAt(q.trueSubPixel);
    r.points.push_back(q);
  }
  compensateWithOwnModel(r, *e, c);
  compensateWithGivenModel(r, *e, c);
  eq16(r, scan, c);
  return r;
}

// ---------------------------------------------------------------------------------------------
// Random error, its bound, and the calibration.

class BoundOnce {
 public:
  explicit BoundOnce(const std::optional<PhotometricParams>& photometry) : photometry_(photometry) {}
  const Result<RandomErrorBound>& get() {
    if (!bound_) bound_ = randomErrorBound(*photometry_);
    return *bound_;
  }

 private:
  const std::optional<PhotometricParams>& photometry_;
  std::optional<Result<RandomErrorBound>> bound_;
};

void analyseRandomError(const SequenceRecord& s, std::span<const PositionRecord> positions, BoundOnce& bound,
                        const Context& c) {
  std::vector<double> stdX, stdY;
  for (const PositionRecord& p : positions) {
    if (p.stats.count < 2) continue;  // a std needs two centroids
    stdX.push_back(p.stats.stdXPx);
    stdY.push_back(p.stats.stdYPx);
  }
  if (stdX.empty()) return c.notComputed(s.name + ": random error", "no position has two or more centroids");
  RandomErrorResult r;
  r.ordinal = s.ordinal;
  r.name = s.name;
  r.procedure = s.procedure;
  r.positions = stdX.size();
  r.xPx = *mean(stdX);
  r.yPx = *mean(stdY);
  if (!c.records.photometry) {
    c.notComputed(
        s.name + ": random error bound",
        "no photometry: " + (c.records.photometryMissing.empty()
                                 ? std::string("the bench file's [sensor] photometric keys are absent")
                                 : c.records.photometryMissing));
  } else if (const auto& b = bound.get(); !b) {
    c.notComputed(s.name + ": random error bound", b.error().message);
  } else if (auto vs = compareWithBound(r.xPx, r.yPx, *b)) {
    r.bound = *vs;
  } else {
    c.notComputed(s.name + ": random error bound", vs.error().message);
  }
  c.out.randomErrors.push_back(std::move(r));
}

struct AfterModels {
  std::optional<ScurveModels> models;
  std::string source;
  std::string missing;  // why there are none
};

AfterModels afterModels(const Context& c) {
  if (c.options.givenModel) return {c.options.givenModel, "--model", {}};
  if (c.out.centreModels) return {c.out.centreModels, "centre scans " + c.out.centreModelNames, {}};
  return {std::nullopt,
          {},
          "no S-curve models: the session lacks a fitted centre scan (starting at outer = inner = 0) along x "
          "or y, and no --model was given"};
}

void calibrateGrid(const SequenceRecord& s, std::span<const PositionRecord> positions, const Context& c) {
  const std::string what = s.name + ": calibration";
  std::vector<GridRecord> grid;
  grid.reserve(positions.size());
  for (const PositionRecord& p : positions)
    grid.push_back(GridRecord{p.outerDeg, p.innerDeg, p.stats.meanXPx, p.stats.meanYPx, p.stats.stdXPx,
                              p.stats.stdYPx, p.stats.count});
  const auto failed = static_cast<std::size_t>(
      std::count_if(grid.begin(), grid.end(), [](const GridRecord& g) { return g.count == 0; }));
  const std::size_t unreached =
      s.plannedPositions > positions.size() ? s.plannedPositions - positions.size() : 0;
  if ((failed > 0 || unreached > 0) && !c.options.calibration.allowMissingPositions)
    return c.notComputed(what,
                         "the grid misses " + std::to_string(failed + unreached) + " of its " +
                             std::to_string(std::max(s.plannedPositions, positions.size())) + " positions (" +
                             std::to_string(failed) + " without a centroid, " + std::to_string(unreached) +
                             " never reached) and the calibration options do not allow missing positions");

  CalibrationOptions options = c.options.calibration;
  if (c.options.calibrationNominalFromGeometry) options.nominal = c.records.geometry.params();
  AfterModels after = afterModels(c);
  auto result = calibrateBeforeAfter(grid, options, after.models);
  if (!result && after.models) {
    // The "before" stands without the models that could not be applied.
    c.notComputed(what + " after compensation", result.error().message);
    after.models.reset();
    after.missing.clear();
    result = calibrateBeforeAfter(grid, options);
  }
  if (!result) return c.notComputed(what, result.error().message);
  if (!result->before.calibration.usable) return c.notComputed(what, result->before.calibration.reason);
  if (!after.missing.empty()) c.notComputed(what + " after compensation", after.missing);
  if (result->after && !result->after->calibration.usable) {
    c.notComputed(what + " after compensation", result->after->calibration.reason);
    result->after.reset();
    result->improvementPct.reset();
  }
  const bool compensated = result->after.has_value();
  c.out.calibration =
      CalibrationOutcome{s.ordinal, s.name, std::move(*result), compensated ? after.source : "",
                         std::vector<PositionRecord>(positions.begin(), positions.end())};
}

// ---------------------------------------------------------------------------------------------
// The session.

struct CentreScan {
  std::string name;
  HarmonicModel model;
};

// Table 2 a scan at a time, as fieldTable() builds it from all of them (the same rows and entries,
// in the same order). A row needs its axis' centre model: a scan that comes before its axis'
// centre scan waits for it (or for finish()), the others are compensated as they come.
class IncrementalFieldTable {
 public:
  IncrementalFieldTable(const BenchGeometry& geometry, int harmonics,
                        const std::optional<ScurveModels>& given)
      : geometry_(geometry), harmonics_(harmonics) {
    if (given) {
      axes_[0].given = axes_[0].centreModel = given->x;
      axes_[1].given = axes_[1].centreModel = given->y;
    }
  }

  void add(ScanRecord scan, bool startsAtCentre) {
    Axis& a = axes_[scan.axis == ScanAxis::Outer ? 0 : 1];
    a.any = true;
    // fieldTable's centre scan: the first starting at the centre, first in the table even when
    // a given model replaces its own.
    const bool centre = !a.centreName && startsAtCentre;
    if (centre) a.centreName = scan.name;
    auto analysed = analyseFieldTableScan(scan, geometry_, harmonics_);
    if (!analysed) {
      (centre ? a.centreAnalysis : a.otherAnalysis)
          .push_back({"field table row " + scan.name, analysed.error().message});
    } else if (centre) {
      if (!a.given) a.centreModel = analysed->model;
      a.centreRow = fieldTableRow(scan, *analysed, a.centreModel, !a.given, geometry_, a.centreRows);
    } else if (a.given || a.centreName) {
      addRow(a, scan, *analysed);
    } else {
      a.waiting.push_back(Waiting{std::move(scan), std::move(*analysed)});
      return;
    }
    if (centre) release(a);
  }

  FieldTable finish() {
    FieldTable out;
    for (ScanAxis axis : {ScanAxis::Outer, ScanAxis::Inner}) {
      Axis& a = axes_[axis == ScanAxis::Outer ? 0 : 1];
      if (!a.any) continue;
      release(a);
      const auto append = [&](const std::vector<NotComputed>& entries) {
        out.notComputed.insert(out.notComputed.end(), entries.begin(), entries.end());
      };
      append(a.centreAnalysis);
      append(a.otherAnalysis);
      if (!a.centreModel)
        out.notComputed.push_back(noCentreModel(axis, a.centreName ? &*a.centreName : nullptr));
      append(a.centreRows);
      append(a.otherRows);
      if (a.centreRow) out.rows.push_back(std::move(*a.centreRow));
      for (FieldTableRow& row : a.rows) out.rows.push_back(std::move(row));
    }
    return out;
  }

 private:
  struct Waiting {
    ScanRecord scan;
    FieldTableScan analysed;
  };
  struct Axis {
    std::optional<HarmonicModel> given;
    bool any = false;
    std::optional<std::string> centreName;
    std::optional<HarmonicModel> centreModel;
    // fieldTable's order: every scan's analysis (the centre's first), then the missing centre
    // model, then every row's compensation.
    std::vector<NotComputed> centreAnalysis, otherAnalysis, centreRows, otherRows;
    std::optional<FieldTableRow> centreRow;
    std::vector<FieldTableRow> rows;
    std::vector<Waiting> waiting;  // before the centre scan, without a given model
  };

  void addRow(Axis& a, const ScanRecord& scan, const FieldTableScan& analysed) {
    if (auto row = fieldTableRow(scan, analysed, a.centreModel, false, geometry_, a.otherRows))
      a.rows.push_back(std::move(*row));
  }
  void release(Axis& a) {
    for (const Waiting& w : a.waiting) addRow(a, w.scan, w.analysed);
    a.waiting.clear();
    a.waiting.shrink_to_fit();
  }

  const BenchGeometry& geometry_;
  int harmonics_ = 0;
  std::array<Axis, 2> axes_;
};

struct Scans {
  bool offCentre = false;
  double longestS = 0.0;
  std::optional<double> smallestAmplitudePx;
  // Per image axis (x, y): the first scan starting at the centre, and its model when it was fitted.
  std::array<std::optional<std::optional<CentreScan>>, 2> centre;
};

void analyseScurveSequence(const SequenceRecord& s, std::span<const PositionRecord> present, Scans& scans,
                           IncrementalFieldTable& table, const Context& c) {
  if (!s.scannedAxis) return c.notComputed(s.name, "an S-curve sequence without a scanned axis");
  const ScanAxis axis = *s.scannedAxis;
  std::vector<ScanPosition> scan;
  scan.reserve(present.size());
  for (const PositionRecord& p : present) scan.push_back(scanPosition(p, axis));
  const auto [first, last] = std::minmax_element(
      present.begin(), present.end(), [](const auto& a, const auto& b) { return a.timeS < b.timeS; });
  scans.longestS = std::max(scans.longestS, last->timeS - first->timeS);
  const bool centre = atCentre(present.front().outerDeg, present.front().innerDeg);
  scans.offCentre = scans.offCentre || !centre;

  auto r = analyseScan(s, axis, present, scan, c);
  auto& centreOfAxis = scans.centre[axis == ScanAxis::Outer ? 0 : 1];
  if (centre && !centreOfAxis) {
    centreOfAxis.emplace();
    if (r && r->fitUsable) *centreOfAxis = CentreScan{s.name, r->model};
  }
  if (r && r->fitUsable)
    scans.smallestAmplitudePx =
        std::min(scans.smallestAmplitudePx.value_or(r->sine.model.amplitudePx), r->sine.model.amplitudePx);
  if (r) c.out.scurves.push_back(std::move(*r));
  table.add(ScanRecord{s.name, s.procedure, axis, std::move(scan)}, centre);
}

// The scans of one scurve_2d procedure, in order, with the mean centroid along the other image axis.
struct CrossGroup {
  std::string name;
  ScanAxis axis = ScanAxis::Outer;
  std::vector<ScanRecord> scans;
  std::vector<double> crossDeg;
  std::vector<double> crossMeanPx;
  // Each scan's own fit: its index in the session's S-curve results, taken when it is collected
  // (by name it would depend on what else arrived under that name).
  std::vector<std::size_t> results;
};

// The procedure's name: its scans are named "<name>@cross<k>" (acquisition's CrossScans).
std::string crossGroupName(const std::string& scanName) {
  const auto at = scanName.rfind("@cross");
  return at == std::string::npos ? scanName : scanName.substr(0, at);
}

// A scurve_2d procedure analysed once its last scan has come: what it adds to the session's
// results and not-computed entries at the end.
struct ClosedGroup {
  std::optional<Scurve2dResult> result;
  std::vector<NotComputed> notComputed;
};
Result<ClosedGroup> analyseCrossGroup(const CrossGroup& g, const Context& c);

// Only the procedure being measured is held: its scans are consecutive among the cross scans.
struct CrossGroups {
  std::optional<CrossGroup> open;
  std::vector<ClosedGroup> closed;

  Status close(const Context& c) {
    if (!open) return {};
    auto g = analyseCrossGroup(*open, c);
    if (!g) return tl::unexpected(g.error());
    closed.push_back(std::move(*g));
    open.reset();
    return {};
  }
};

Status collectCrossScan(const SequenceRecord& s, std::span<const PositionRecord> present, CrossGroups& groups,
                        const Context& c) {
  if (!s.scannedAxis) {
    c.notComputed(s.name, "an S-curve sequence without a scanned axis");
    return {};
  }
  const ScanAxis axis = *s.scannedAxis;
  const bool outer = axis == ScanAxis::Outer;
  std::vector<ScanPosition> scan;
  scan.reserve(present.size());
  double crossSum = 0.0;
  for (const PositionRecord& p : present) {
    scan.push_back(scanPosition(p, axis));
    crossSum += outer ? p.stats.meanYPx : p.stats.meanXPx;
  }
  auto r = analyseScan(s, axis, present, scan, c);
  if (!r) return {};
  c.out.scurves.push_back(std::move(*r));
  const std::string group = crossGroupName(s.name);
  if (!groups.open || groups.open->name != group || groups.open->axis != axis) {
    if (auto closed = groups.close(c); !closed) return closed;
    groups.open = CrossGroup{group, axis, {}, {}, {}, {}};
  }
  CrossGroup& g = *groups.open;
  g.scans.push_back(ScanRecord{s.name, s.procedure, axis, std::move(scan)});
  g.crossDeg.push_back(outer ? present.front().innerDeg : present.front().outerDeg);
  g.crossMeanPx.push_back(crossSum / static_cast<double>(present.size()));
  g.results.push_back(c.out.scurves.size() - 1);
  return {};
}

double wrappedPhaseDifference(double a, double b) {
  double d = std::remainder(a - b, 2.0 * std::numbers::pi);
  return std::abs(d);
}

// Each scan compensated with its own model and the first scan's: Table 2's machinery with the
// first scan as the "centre".
Result<ClosedGroup> analyseCrossGroup(const CrossGroup& g, const Context& c) {
  ClosedGroup closed;
  const std::string what = g.name + ": S-curve against the other axis' sub-pixel phase";
  if (g.scans.size() < 2) {
    closed.notComputed.push_back({what, "fewer than two of its scans could be analysed"});
    return closed;
  }
  const ScurveScanResult* first = &c.out.scurves[g.results.front()];
  FieldTableOptions o;
  o.harmonics = c.options.harmonics;
  (g.axis == ScanAxis::Outer ? o.centreModelX : o.centreModelY) = first->model;
  auto table = fieldTable(g.scans, c.records.geometry, o);
  if (!table) return tl::unexpected(table.error());
  closed.notComputed = std::move(table->notComputed);
  Scurve2dResult out;
  out.name = g.name;
  out.scannedAxis = g.axis;
  for (const FieldTableRow& row : table->rows) {
    const auto index =
        static_cast<std::size_t>(std::find_if(g.scans.begin(), g.scans.end(),
                                              [&](const ScanRecord& r) { return r.name == row.name; }) -
                                 g.scans.begin());
    if (index >= g.scans.size() || !row.stdAfterCentreModelPx) continue;
    const ScurveScanResult* own = &c.out.scurves[g.results[index]];
    Scurve2dRow r;
    r.name = row.name;
    r.crossDeg = g.crossDeg[index];
    r.crossSubPixel = g.crossMeanPx[index] - std::floor(g.crossMeanPx[index]);
    r.amplitudePx = own->sine.model.amplitudePx;
    r.phaseRad = own->sine.model.phaseRad;
    r.stdBeforePx = row.stdBeforePx;
    r.stdAfterOwnModelPx = row.stdAfterOwnModelPx;
    r.improvementOwnModelPct = row.improvementOwnModelPct;
    r.stdAfterFirstModelPx = *row.stdAfterCentreModelPx;
    r.improvementFirstModelPct = row.improvementCentreModelPct.value_or(0.0);
    r.oneDimensionalHolds =
        r.improvementOwnModelPct > 0.0 && r.improvementFirstModelPct >= 0.8 * r.improvementOwnModelPct;
    out.rows.push_back(r);
  }
  if (out.rows.size() < 2) {
    closed.notComputed.push_back({what, "fewer than two of its scans could be compensated"});
    return closed;
  }
  out.amplitudeMinPx = out.rows.front().amplitudePx;
  out.amplitudeMaxPx = out.rows.front().amplitudePx;
  for (const auto& r : out.rows) {
    out.amplitudeMinPx = std::min(out.amplitudeMinPx, r.amplitudePx);
    out.amplitudeMaxPx = std::max(out.amplitudeMaxPx, r.amplitudePx);
    out.phaseSpreadRad =
        std::max(out.phaseSpreadRad, wrappedPhaseDifference(r.phaseRad, out.rows.front().phaseRad));
    if (r.oneDimensionalHolds) ++out.holds;
  }
  const char* along = g.axis == ScanAxis::Outer ? "x" : "y";
  const char* across = g.axis == ScanAxis::Outer ? "y" : "x";
  out.assessment =
      std::string("The ") + along + " S-curve's amplitude ranges " + fixed(out.amplitudeMinPx, 4) + " .. " +
      fixed(out.amplitudeMaxPx, 4) + " px and its phase " + fixed(out.phaseSpreadRad, 2) + " rad over " +
      std::to_string(out.rows.size()) + " " + across +
      " sub-pixel phases; the first scan's model keeps at least 80 % of each scan's own improvement at " +
      std::to_string(out.holds) + " of them (the one-dimensional model " +
      (out.holds == out.rows.size() ? "holds everywhere" : "does not hold everywhere") + ").";
  closed.result = std::move(out);
  return closed;
}

}  // namespace

Status SessionAnalysisOptions::validate() const {
  const auto bad = [](const std::string& m) { return fail(Errc::InvalidArgument, "analyseSession: " + m); };
  if (method != TruthMethod::Optics && method != TruthMethod::LinearFit &&
      method != TruthMethod::LinearJointFit)
    return bad("unknown truth method");
  if (harmonics < 0 || harmonics > kMaxHarmonics)
    return bad("harmonics " + std::to_string(harmonics) + " outside 0 .. " + std::to_string(kMaxHarmonics));
  if (folds < 2) return bad("folds " + std::to_string(folds) + " must be at least 2");
  if (givenModel) {
    for (const auto& [name, model] : {std::pair{"x", &givenModel->x}, std::pair{"y", &givenModel->y}})
      if (auto c = compensate(*model, 0.0); !c)
        return bad(std::string("the given model along ") + name + ": " + c.error().message);
  }
  CalibrationOptions calibrationChecked = calibration;
  // A nominal the records' geometry replaces need not be valid.
  if (calibrationNominalFromGeometry) calibrationChecked.nominal = BenchGeometryParams::paperDefaults();
  if (auto c = calibrationChecked.validate(); !c) return bad(c.error().message);
  return {};
}

struct SessionAnalyser::State {
  State(SessionRecords f, const SessionAnalysisOptions& o, ScanSink k)
      : facts(std::move(f)),
        options(o),
        sink(std::move(k)),
        table(facts.geometry, options.harmonics, options.givenModel),
        bound(facts.photometry) {}

  Context context() { return Context{facts, options, out}; }

  SessionRecords facts;  // without sequences
  SessionAnalysisOptions options;
  ScanSink sink;
  SessionAnalysis out;
  std::size_t leadingEntries = 0;  // the not-computed entries about the whole session, first
  // With the drift correction, the revisits given before the first sequence; else those seen.
  std::optional<Revisits> givenRevisits;
  std::vector<PositionRecord> references;
  Scans scans;
  IncrementalFieldTable table;
  CrossGroups crossGroups;
  BoundOnce bound;
  std::optional<SequenceRecord> grid;  // the first grid sequence, without its positions
  std::vector<PositionRecord> gridPositions;
  bool failed = false;
};

SessionAnalyser::SessionAnalyser(std::unique_ptr<State> state) : state_(std::move(state)) {}
SessionAnalyser::SessionAnalyser(SessionAnalyser&&) noexcept = default;
SessionAnalyser& SessionAnalyser::operator=(SessionAnalyser&&) noexcept = default;
SessionAnalyser::~SessionAnalyser() = default;

Result<SessionAnalyser> SessionAnalyser::create(SessionRecords facts, const SessionAnalysisOptions& options,
                                                std::vector<PositionRecord> references, ScanSink sink) {
  if (auto v = options.validate(); !v) return tl::unexpected(v.error());
  facts.sequences.clear();
  auto state = std::make_unique<State>(std::move(facts), options, std::move(sink));
  const Context c = state->context();
  if (!state->facts.completed) c.notComputed("session", "aborted or interrupted: results are partial");
  state->leadingEntries = state->out.notComputed.size();
  if (options.driftCorrected) {
    state->givenRevisits = referenceRevisits(references);
    const std::optional<Revisits>& revisits = state->givenRevisits;
    if (revisits && revisits->elsewhere > 0)
      c.notComputed("drift", std::to_string(revisits->elsewhere) +
                                 " reference revisits at other angles than the first one are left out");
    if (!revisits) c.notComputed("drift correction", "the session has no reference revisit with centroids");
  }
  return SessionAnalyser(std::move(state));
}

Status SessionAnalyser::add(const SequenceRecord& s) {
  State& st = *state_;
  if (st.failed) return fail(Errc::InvalidArgument, "SessionAnalyser::add after an error or finish()");
  for (const PositionRecord& p : s.positions) {
    if (auto v = checkPosition(s, p); !v) {
      st.failed = true;
      return v;
    }
  }
  for (const PositionRecord& p : s.positions)
    if (p.role == PositionRole::Reference && p.stats.count > 0) st.references.push_back(p);
  const Context c = st.context();
  const std::string_view tag = s.analysis;
  if (tag == analysis_kind::kNone) return {};
  const bool scurve = tag == analysis_kind::kSCurve;
  const bool cross = tag == analysis_kind::kSCurve2d;
  const bool isGrid = tag == analysis_kind::kGrid;
  if (!scurve && !cross && !isGrid && tag != analysis_kind::kRandomError) {
    c.notComputed(s.name, "unknown analysis tag '" + s.analysis + "'");
    return {};
  }
  const std::vector<DriftPoint>* correction = st.givenRevisits ? &st.givenRevisits->points : nullptr;
  std::vector<PositionRecord> positions = measurementPositions(s, correction);
  std::vector<PositionRecord> present;
  present.reserve(positions.size());
  std::copy_if(positions.begin(), positions.end(), std::back_inserter(present),
               [](const PositionRecord& p) { return p.stats.count > 0; });
  if (present.empty()) {
    c.notComputed(s.name, "no measurement position produced a centroid");
    return {};
  }
  const std::size_t scansBefore = st.out.scurves.size();
  if (scurve) {
    analyseScurveSequence(s, present, st.scans, st.table, c);
  } else if (cross) {
    if (auto collected = collectCrossScan(s, present, st.crossGroups, c); !collected) {
      st.failed = true;
      return collected;
    }
  } else {
    analyseRandomError(s, present, st.bound, c);
    if (isGrid && !st.grid) {
      st.grid =
          SequenceRecord{s.ordinal, s.name, s.procedure, s.analysis, s.scannedAxis, s.plannedPositions, {}};
      st.gridPositions = std::move(positions);
    } else if (isGrid) {
      c.notComputed(s.name + ": calibration",
                    "only the first grid sequence (" + st.grid->name + ") is calibrated");
    }
  }
  if (st.sink && st.out.scurves.size() > scansBefore) {
    ScurveScanResult& scan = st.out.scurves.back();
    if (auto taken = st.sink(scan); !taken) {
      st.failed = true;
      return taken;
    }
    scan.points.clear();
    scan.points.shrink_to_fit();
  }
  return {};
}

Result<SessionAnalysis> SessionAnalyser::finish() {
  State& st = *state_;
  if (st.failed)
    return fail(Errc::InvalidArgument, "SessionAnalyser::finish after an error or a first finish()");
  st.failed = true;  // once
  const Context c = st.context();
  SessionAnalysis& out = st.out;
  std::optional<Revisits> seen;
  if (!st.options.driftCorrected) {
    seen = referenceRevisits(st.references);
    if (seen && seen->elsewhere > 0) {
      const auto at = out.notComputed.begin() + static_cast<std::ptrdiff_t>(st.leadingEntries);
      out.notComputed.insert(at, NotComputed{"drift", std::to_string(seen->elsewhere) +
                                                          " reference revisits at other angles than the "
                                                          "first one are left out"});
    }
  }
  const std::optional<Revisits>& revisits = st.options.driftCorrected ? st.givenRevisits : seen;

  const Scans& scans = st.scans;
  if (scans.centre[0] && *scans.centre[0] && scans.centre[1] && *scans.centre[1]) {
    out.centreModels = ScurveModels{(*scans.centre[0])->model, (*scans.centre[1])->model};
    out.centreModelNames = (*scans.centre[0])->name + ", " + (*scans.centre[1])->name;
  }
  if (scans.offCentre) {
    FieldTable table = st.table.finish();
    out.notComputed.insert(out.notComputed.end(), table.notComputed.begin(), table.notComputed.end());
    table.notComputed.clear();
    out.fieldTable = std::move(table);
  }
  if (auto closed = st.crossGroups.close(c); !closed) return tl::unexpected(closed.error());
  for (ClosedGroup& g : st.crossGroups.closed) {
    out.notComputed.insert(out.notComputed.end(), g.notComputed.begin(), g.notComputed.end());
    if (g.result) out.scurve2d.push_back(std::move(*g.result));
  }
  if (st.grid) calibrateGrid(*st.grid, st.gridPositions, c);
  if (revisits && !revisits->points.empty())
    out.drift = driftReport(*revisits, scans.longestS, scans.smallestAmplitudePx);
  return std::move(out);
}

Result<SessionAnalysis> analyseSession(const SessionRecords& records, const SessionAnalysisOptions& options) {
  if (auto v = options.validate(); !v) return tl::unexpected(v.error());
  if (auto v = checkRecords(records); !v) return tl::unexpected(v.error());
  std::vector<PositionRecord> references;
  if (options.driftCorrected) {
    for (const SequenceRecord& s : records.sequences)
      for (const PositionRecord& p : s.positions)
        if (p.role == PositionRole::Reference) references.push_back(p);
  }
  SessionRecords facts{records.session,          records.completed,         records.geometry,
                       records.knownOffsetXPx,   records.knownOffsetYPx,    records.photometry,
                       records.photometrySource, records.photometryMissing, {}};
  auto analyser = SessionAnalyser::create(std::move(facts), options, std::move(references));
  if (!analyser) return tl::unexpected(analyser.error());
  for (const SequenceRecord& s : records.sequences)
    if (auto added = analyser->add(s); !added) return tl::unexpected(added.error());
  return analyser->finish();
}

}  // namespace sb::analysis
