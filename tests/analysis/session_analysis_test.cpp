#include "analysis/session_analysis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "analysis/random.h"
#include "support/session_analysis_equal.h"

namespace sb::analysis {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

const BenchGeometry& geometry() {
  static const BenchGeometry g = *BenchGeometry::create(BenchGeometryParams::paperDefaults());
  return g;
}

// The S-curve each synthetic scan carries along its image axis: measured = true + A sin(2 pi true + phi) + B.
struct Injected {
  double amplitudePx = 0.05;
  double phaseRad = 0.7;
  double offsetPx = 0.0;
  double noisePx = 0.0;
};

// A drift of every centroid, linear in time (px per second), seen by scans and revisits alike.
struct Drift {
  double xPxPerS = 0.0;
  double yPxPerS = 0.0;
};

// SessionRecords has no default constructor (its geometry is a validated BenchGeometry), and
// -Wmissing-field-initializers wants every member spelled.
SessionRecords recordsOn(const BenchGeometry& g) {
  return SessionRecords{0, true, g, std::nullopt, std::nullopt, std::nullopt, "", "", {}};
}

// Builds sessions position by position, with a clock that advances `stepS` per position.
class SessionBuilder {
 public:
  explicit SessionBuilder(double stepS = 10.0) : records_(recordsOn(geometry())), stepS_(stepS) {}

  SessionBuilder& drift(Drift d) {
    drift_ = d;
    return *this;
  }

  // The paper's scan: `steps` steps of 0.0004 deg from startDeg on the scanned axis, the other fixed.
  SessionBuilder& scan(std::string name, ScanAxis axis, double startDeg, double otherDeg, Injected s,
                       int steps = 150, std::uint64_t seed = 1) {
    SequenceRecord& q = sequence(std::move(name), "scurve", analysis_kind::kSCurve);
    q.scannedAxis = axis;
    Random rng(seed);
    for (int i = 0; i < steps; ++i) {
      const double cmd = startDeg + 0.0004 * i;
      const double outer = axis == ScanAxis::Outer ? cmd : otherDeg;
      const double inner = axis == ScanAxis::Outer ? otherDeg : cmd;
      const ImagePoint p = *geometry().imagePoint(outer, inner);
      const double truePx = axis == ScanAxis::Outer ? p.xPx : p.yPx;
      const double measured = truePx + s.amplitudePx * std::sin(kTwoPi * truePx + s.phaseRad) + s.offsetPx +
                              rng.normal(0.0, s.noisePx);
      ImagePoint m = p;
      (axis == ScanAxis::Outer ? m.xPx : m.yPx) = measured;
      position(q, outer, inner, m, 0.003, 20);
    }
    return *this;
  }

  // Positions with chosen per-position stds (x: stdX[i], y: 2 stdX[i]) and counts.
  SessionBuilder& randomPositions(std::string name, std::span<const double> stdX,
                                  std::span<const std::size_t> counts) {
    SequenceRecord& q = sequence(std::move(name), "random", analysis_kind::kRandomError);
    for (std::size_t i = 0; i < stdX.size(); ++i) {
      const double outer = 0.3 * static_cast<double>(i);
      position(q, outer, -outer, *geometry().imagePoint(outer, -outer), stdX[i], counts[i]);
      q.positions.back().stats.stdYPx = 2.0 * stdX[i];
    }
    return *this;
  }

  // A noise-free grid where `truth` images each position; `missing` positions produce no centroid.
  SessionBuilder& grid(std::string name, const BenchGeometryParams& truth,
                       std::vector<std::size_t> missing = {}) {
    SequenceRecord& q = sequence(std::move(name), "grid", analysis_kind::kGrid);
    const BenchGeometry g = *BenchGeometry::create(truth);
    const auto records = *gridRecordsFromGeometry(g, *squareGrid(8.0, 2.0));
    for (std::size_t i = 0; i < records.size(); ++i) {
      const bool gone = std::find(missing.begin(), missing.end(), i) != missing.end();
      position(q, records[i].outerDeg, records[i].innerDeg, {records[i].xPx, records[i].yPx}, 0.003,
               gone ? 0 : 20);
    }
    return *this;
  }

  // A revisit of the reference position (outer = inner = 1 deg) inside the current sequence.
  SessionBuilder& revisit() {
    SequenceRecord& q = records_.sequences.back();
    position(q, 1.0, 1.0, *geometry().imagePoint(1.0, 1.0), 0.003, 20);
    q.positions.back().role = PositionRole::Reference;
    --q.plannedPositions;
    return *this;
  }

  SequenceRecord& sequence(std::string name, std::string procedure, std::string_view tag) {
    SequenceRecord q;
    q.ordinal = static_cast<std::int64_t>(records_.sequences.size()) + 1;
    q.name = std::move(name);
    q.procedure = std::move(procedure);
    q.analysis = std::string(tag);
    records_.sequences.push_back(std::move(q));
    return records_.sequences.back();
  }

  SessionRecords& records() { return records_; }

 private:
  void position(SequenceRecord& q, double outerDeg, double innerDeg, ImagePoint centroid, double stdPx,
                std::size_t count) {
    PositionRecord p;
    p.ordinal = static_cast<std::int64_t>(q.positions.size());
    p.outerDeg = outerDeg;
    p.innerDeg = innerDeg;
    p.timeS = timeS_;
    p.stats = PositionStats{centroid.xPx + drift_.xPxPerS * timeS_, centroid.yPx + drift_.yPxPerS * timeS_,
                            stdPx, stdPx, count};
    q.positions.push_back(p);
    ++q.plannedPositions;
    timeS_ += stepS_;
  }

  SessionRecords records_;
  Drift drift_;
  double stepS_;
  double timeS_ = 0.0;
};

bool listed(const SessionAnalysis& a, const std::string& what, const std::string& whyPart) {
  for (const NotComputed& n : a.notComputed)
    if (n.what == what && n.why.find(whyPart) != std::string::npos) return true;
  return false;
}

const ScurveScanResult* scurve(const SessionAnalysis& a, const std::string& name) {
  for (const ScurveScanResult& r : a.scurves)
    if (r.name == name) return &r;
  return nullptr;
}

double wrapped(double rad) {
  return std::remainder(rad, kTwoPi);
}

BenchGeometryParams chosenOptics() {
  BenchGeometryParams t = BenchGeometryParams::paperDefaults();
  t.focalPx += 4.0;
  t.distortion.k1 = 0.02;
  t.mountZDeg = 0.2;
  return t;
}

TEST(SessionAnalysis, CentreScansGiveTheirSineBackAndTheCompensationRemovesIt) {
  SessionBuilder b;
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7})
      .scan("center-y", ScanAxis::Inner, 0.0, 0.0, {0.04, -1.2});
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->scurves.size(), 2u);
  const ScurveScanResult& x = a->scurves[0];
  EXPECT_EQ(x.name, "center-x");
  EXPECT_EQ(x.positions, 150u);
  EXPECT_NEAR(x.sine.model.amplitudePx, 0.05, 1e-4);
  // The estimated offset absorbs the mean of the sine over the scan's 3.04 px: the phase moves a little.
  EXPECT_NEAR(wrapped(x.sine.model.phaseRad - 0.7), 0.0, 0.02);
  EXPECT_NEAR(x.stdBeforePx, 0.05 / std::sqrt(2.0), 0.002);
  ASSERT_TRUE(x.stdAfterPx && x.improvementPct);
  EXPECT_LT(*x.stdAfterPx, 1e-9);
  EXPECT_GT(*x.improvementPct, 99.99);
  EXPECT_NEAR(x.fieldAngleDeg, 0.03, 0.01);
  ASSERT_EQ(x.points.size(), 150u);
  for (const ScurvePointResult& p : x.points) {
    EXPECT_NEAR(p.fittedPx, p.errorPx, 1e-9);
    EXPECT_NEAR(p.compensatedErrorPx, 0.0, 1e-9);
    EXPECT_GE(p.trueSubPixel, 0.0);
    EXPECT_LT(p.trueSubPixel, 1.0);
    EXPECT_FALSE(p.compensatedGivenModelErrorPx);
  }
  ASSERT_TRUE(x.outOfSample);
  EXPECT_EQ(x.outOfSample->harmonics, 1);
  EXPECT_LT(x.outOfSample->outOfSampleRmsPx, 1e-9);
  const ScurveScanResult& y = a->scurves[1];
  EXPECT_EQ(y.scannedAxis, ScanAxis::Inner);
  EXPECT_NEAR(y.sine.model.amplitudePx, 0.04, 1e-4);
  EXPECT_NEAR(wrapped(y.sine.model.phaseRad + 1.2), 0.0, 0.02);

  ASSERT_TRUE(a->centreModels);
  EXPECT_EQ(a->centreModelNames, "center-x, center-y");
  EXPECT_NEAR(a->centreModels->x.valueAt(0.25), x.model.valueAt(0.25), 1e-15);
  EXPECT_FALSE(a->fieldTable);  // every scan is at the centre
  EXPECT_FALSE(a->drift);
  EXPECT_TRUE(listed(*a, "center-x: phase of eq. 16", "collimator alignment"));
  EXPECT_TRUE(listed(*a, "center-y: phase of eq. 16", "collimator alignment"));
  EXPECT_EQ(a->notComputed.size(), 2u);
}

TEST(SessionAnalysis, AKnownOffsetGivesThePhaseOfEq16WhileTheFittedPhaseIsShiftedBy2PiB) {
  constexpr double kB = 0.1;
  SessionBuilder b;
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7, kB});
  b.records().knownOffsetXPx = 0.0;
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a && a->scurves.size() == 1u);
  const ScurveScanResult& x = a->scurves[0];
  ASSERT_TRUE(x.phaseEq16Rad && x.offsetEq16Px);
  EXPECT_NEAR(*x.phaseEq16Rad, 0.7, 1e-9);
  EXPECT_NEAR(*x.offsetEq16Px, kB, 1e-9);
  EXPECT_NEAR(wrapped(x.sine.model.phaseRad - (0.7 - kTwoPi * kB)), 0.0, 0.02);
  EXPECT_FALSE(listed(*a, "center-x: phase of eq. 16", ""));

  // A line as the truth absorbs B: no eq. 16 even with the offset known.
  SessionAnalysisOptions linear;
  linear.method = TruthMethod::LinearFit;
  const auto l = analyseSession(b.records(), linear);
  ASSERT_TRUE(l && l->scurves.size() == 1u);
  EXPECT_FALSE(l->scurves[0].phaseEq16Rad);
  EXPECT_TRUE(listed(*l, "center-x: phase of eq. 16", "line"));
}

TEST(SessionAnalysis, HarmonicsAreFittedCheckedOutOfSampleAndUsedForCompensation) {
  SessionBuilder b;
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7, 0.0, 0.002});
  SessionAnalysisOptions o;
  o.harmonics = 3;
  o.folds = 3;
  const auto a = analyseSession(b.records(), o);
  ASSERT_TRUE(a && a->scurves.size() == 1u);
  const ScurveScanResult& x = a->scurves[0];
  ASSERT_TRUE(x.harmonic);
  EXPECT_EQ(x.model.harmonics(), 3);
  EXPECT_NEAR(x.harmonic->terms[0].amplitudePx, 0.05, 0.002);
  ASSERT_TRUE(x.outOfSample);
  EXPECT_EQ(x.outOfSample->harmonics, 3);
  EXPECT_EQ(x.outOfSample->folds, 3);
  // Noise of 0.002 px stays: in sample and out of sample alike.
  EXPECT_NEAR(x.outOfSample->inSampleRmsPx, 0.002, 0.0005);
  EXPECT_GT(x.outOfSample->ratio, 1.0);
  EXPECT_LT(x.outOfSample->ratio, 1.2);
  ASSERT_TRUE(x.improvementPct);
  EXPECT_GT(*x.improvementPct, 90.0);
}

TEST(SessionAnalysis, FieldScansMakeTable2WithTheCentreScanFirst) {
  SessionBuilder b;
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7})
      .scan("field-x-4", ScanAxis::Outer, 4.0, 0.0, {0.05, 0.7})
      .scan("field-y-6", ScanAxis::Inner, 6.0, 0.0, {0.04, -1.2});
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(a->fieldTable);
  ASSERT_EQ(a->fieldTable->rows.size(), 3u);
  EXPECT_EQ(a->fieldTable->rows[0].name, "center-x");
  EXPECT_TRUE(a->fieldTable->rows[0].centre);
  EXPECT_EQ(a->fieldTable->rows[1].name, "field-x-4");
  EXPECT_NEAR(a->fieldTable->rows[1].fieldAngleDeg, scurve(*a, "field-x-4")->fieldAngleDeg, 1e-12);
  EXPECT_NEAR(scurve(*a, "field-x-4")->fieldAngleDeg, 4.03, 0.01);
  EXPECT_GT(*a->fieldTable->rows[1].improvementCentreModelPct, 95.0);
  EXPECT_DOUBLE_EQ(scurve(*a, "field-y-6")->innerDeg, 6.0);
  // Without a y centre scan the y rows have no centre-model columns, and the session no centre models.
  EXPECT_FALSE(a->fieldTable->rows[2].stdAfterCentreModelPx);
  EXPECT_TRUE(listed(*a, "field table centre-model columns along y", "outer = inner = 0"));
  EXPECT_FALSE(a->centreModels);
  EXPECT_TRUE(a->centreModelNames.empty());
}

// scurve_2d: x scans at several inner angles. Three carry the same S-curve; the fourth its opposite
// (phase + pi), where the first scan's model must make things worse.
TEST(SessionAnalysis, CrossScansShowWhereTheOneDimensionalModelHolds) {
  SessionBuilder b;
  const double crossDeg[] = {0.0, 0.005, 0.01, 0.015};
  for (int k = 0; k < 4; ++k) {
    const double phase = k == 3 ? 0.7 + std::numbers::pi : 0.7;
    b.scan("xy@cross" + std::to_string(k), ScanAxis::Outer, 0.0, crossDeg[k], {0.05, phase}, 150,
           static_cast<std::uint64_t>(k + 1));
    auto& q = b.records().sequences.back();
    q.procedure = "scurve_2d";
    q.analysis = std::string(analysis_kind::kSCurve2d);
  }
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_EQ(a->scurves.size(), 4u);  // each scan is also analysed on its own
  EXPECT_FALSE(a->fieldTable);       // but is no row of Table 2
  EXPECT_FALSE(a->centreModels);     // nor a centre scan
  ASSERT_EQ(a->scurve2d.size(), 1u);
  const auto& g = a->scurve2d.front();
  EXPECT_EQ(g.name, "xy");
  EXPECT_EQ(g.scannedAxis, ScanAxis::Outer);
  ASSERT_EQ(g.rows.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    const auto& r = g.rows[static_cast<std::size_t>(k)];
    EXPECT_DOUBLE_EQ(r.crossDeg, crossDeg[k]);
    EXPECT_NEAR(r.amplitudePx, 0.05, 1e-6);
    EXPECT_GE(r.crossSubPixel, 0.0);
    EXPECT_LT(r.crossSubPixel, 1.0);
    const double y = geometry().imagePoint(0.0, crossDeg[k])->yPx;
    // The phase is taken from the measured centroid along y: here the true one.
    EXPECT_NEAR(r.crossSubPixel, y - std::floor(y), 1e-3);
    EXPECT_EQ(r.oneDimensionalHolds, k != 3) << k;
  }
  EXPECT_GT(g.rows[1].improvementFirstModelPct, 95.0);
  EXPECT_LT(g.rows[3].improvementFirstModelPct, 0.0);
  EXPECT_NEAR(g.phaseSpreadRad, std::numbers::pi, 0.02);
  EXPECT_EQ(g.holds, 3u);
  EXPECT_NE(g.assessment.find("3 of them"), std::string::npos) << g.assessment;
}

// A later sequence of the same name as a cross scan (names are the campaign's, not checked
// unique here) must not stand in for that scan's own fit in the 2-D comparison.
TEST(SessionAnalysis, CrossScansUseTheirOwnFitsWhateverElseSharesTheirName) {
  SessionBuilder b;
  const double crossDeg[] = {0.0, 0.005, 0.01, 0.015};
  for (int k = 0; k < 4; ++k) {
    b.scan("xy@cross" + std::to_string(k), ScanAxis::Outer, 0.0, crossDeg[k], {0.05, 0.7}, 150,
           static_cast<std::uint64_t>(k + 1));
    auto& q = b.records().sequences.back();
    q.procedure = "scurve_2d";
    q.analysis = std::string(analysis_kind::kSCurve2d);
  }
  // The same name, the opposite phase, a plain S-curve scan elsewhere in the field.
  b.scan("xy@cross0", ScanAxis::Outer, 4.0, 0.0, {0.05, 0.7 + std::numbers::pi}, 150, 9);
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->scurve2d.size(), 1u);
  const auto& g = a->scurve2d.front();
  ASSERT_EQ(g.rows.size(), 4u);
  EXPECT_EQ(g.holds, 4u);
  for (const auto& r : g.rows) {
    EXPECT_NEAR(r.amplitudePx, 0.05, 1e-6) << r.name;
    EXPECT_GT(r.improvementFirstModelPct, 95.0) << r.name;
  }
}

TEST(SessionAnalysis, AGivenModelCompensatesEveryScanAndServesAsTheCentreModel) {
  SessionBuilder b;
  b.scan("field-x-4", ScanAxis::Outer, 4.0, 0.0, {0.05, 0.7})
      .scan("field-y-6", ScanAxis::Inner, 6.0, 0.0, {0.04, -1.2});
  SessionAnalysisOptions o;
  // The model of another phase: the residual of a sine compensated with one shifted by 1 rad.
  o.givenModel = ScurveModels{HarmonicModel::fromSine(SineModel{0.05, 1.7, 0.0}),
                              HarmonicModel::fromSine(SineModel{0.04, -1.2, 0.0})};
  const auto a = analyseSession(b.records(), o);
  ASSERT_TRUE(a) << a.error().message;
  const ScurveScanResult* x = scurve(*a, "field-x-4");
  ASSERT_TRUE(x && x->stdAfterGivenModelPx && x->improvementGivenModelPct);
  EXPECT_NEAR(*x->stdAfterGivenModelPx, 2.0 * 0.05 * std::sin(0.5) / std::sqrt(2.0), 0.004);
  for (const ScurvePointResult& p : x->points) ASSERT_TRUE(p.compensatedGivenModelErrorPx);
  const ScurveScanResult* y = scurve(*a, "field-y-6");
  ASSERT_TRUE(y && y->stdAfterGivenModelPx);
  EXPECT_GT(*y->improvementGivenModelPct, 95.0);
  ASSERT_TRUE(a->fieldTable && a->fieldTable->rows.size() == 2u);
  EXPECT_FALSE(a->fieldTable->rows[0].centre);
  EXPECT_TRUE(a->fieldTable->rows[1].improvementCentreModelPct);
}

TEST(SessionAnalysis, RandomErrorIsTheMeanPerPositionStdAndTheBoundNeedsPhotometry) {
  const std::vector<double> stds{0.003, 0.004, 0.003, 0.004, 0.9};
  const std::vector<std::size_t> counts{20, 20, 20, 20, 1};  // one centroid: no std
  SessionBuilder b;
  b.randomPositions("random", stds, counts);
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->randomErrors.size(), 1u);
  const RandomErrorResult& r = a->randomErrors[0];
  EXPECT_EQ(r.positions, 4u);
  EXPECT_NEAR(r.xPx, 0.0035, 1e-15);
  EXPECT_NEAR(r.yPx, 0.007, 1e-15);
  EXPECT_FALSE(r.bound);
  EXPECT_TRUE(listed(*a, "random: random error bound", "[sensor] photometric keys are absent"));

  b.records().photometry = PhotometricParams{20000.0, 0.5, 10.0, 5.0};
  const auto p = analyseSession(b.records());
  ASSERT_TRUE(p && p->randomErrors.size() == 1u);
  const auto& bound = p->randomErrors[0].bound;
  ASSERT_TRUE(bound);
  const auto direct = randomErrorBound(*b.records().photometry);
  ASSERT_TRUE(direct);
  EXPECT_DOUBLE_EQ(bound->boundXPx, direct->meanXPx);
  EXPECT_DOUBLE_EQ(bound->ratioX, 0.0035 / direct->meanXPx);
  EXPECT_DOUBLE_EQ(bound->ratioY, 0.007 / direct->meanYPx);
  EXPECT_TRUE(p->notComputed.empty());
}

TEST(SessionAnalysis, ANoiseFreeGridCalibratesToItsOpticsAndIsCompensatedWithTheCentreModels) {
  const BenchGeometryParams truth = chosenOptics();
  SessionBuilder b;
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7})
      .scan("center-y", ScanAxis::Inner, 0.0, 0.0, {0.04, -1.2})
      .grid("grid", truth);
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(a->calibration);
  const CalibrationOutcome& c = *a->calibration;
  EXPECT_EQ(c.name, "grid");
  EXPECT_EQ(c.modelSource, "centre scans center-x, center-y");
  const CalibrationResult& before = c.result.before.calibration;
  ASSERT_TRUE(before.usable) << before.reason;
  EXPECT_NEAR(before.value(CalibParam::FocalLength), truth.focalPx, 1e-6);
  EXPECT_NEAR(before.value(CalibParam::K1), truth.distortion.k1, 1e-9);
  EXPECT_NEAR(before.value(CalibParam::MountZ), truth.mountZDeg, 1e-8);
  ASSERT_TRUE(c.result.before.accuracy);
  EXPECT_LT(c.result.before.accuracy->rms.totalArcsec, 1e-6);
  // The grid's centroids carry no S-curve, so compensating them adds one: "after" exists, and is worse.
  ASSERT_TRUE(c.result.after && c.result.after->accuracy);
  EXPECT_GT(c.result.after->accuracy->rms.totalArcsec, c.result.before.accuracy->rms.totalArcsec);
  ASSERT_EQ(a->randomErrors.size(), 1u);
  EXPECT_NEAR(a->randomErrors[0].xPx, 0.003, 1e-15);
}

TEST(SessionAnalysis, WithoutModelsTheGridHasNoAfterAndAGivenModelIsNamedAsSource) {
  SessionBuilder b;
  b.grid("grid", chosenOptics());
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a && a->calibration);
  EXPECT_FALSE(a->calibration->result.after);
  EXPECT_TRUE(a->calibration->modelSource.empty());
  EXPECT_TRUE(listed(*a, "grid: calibration after compensation", "no --model"));

  SessionAnalysisOptions o;
  o.givenModel = ScurveModels{HarmonicModel::fromSine(SineModel{0.01, 0.0, 0.0}),
                              HarmonicModel::fromSine(SineModel{0.01, 0.0, 0.0})};
  const auto g = analyseSession(b.records(), o);
  ASSERT_TRUE(g && g->calibration);
  EXPECT_EQ(g->calibration->modelSource, "--model");
  EXPECT_TRUE(g->calibration->result.after);
}

TEST(SessionAnalysis, AGridWithAMissingPositionIsNotCalibratedUnlessTheOptionsAllowIt) {
  const BenchGeometryParams truth = chosenOptics();
  SessionBuilder b;
  b.grid("grid", truth, {40});
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_FALSE(a->calibration);
  EXPECT_TRUE(listed(*a, "grid: calibration", "misses 1 of its 81 positions"));
  ASSERT_EQ(a->randomErrors.size(), 1u);
  EXPECT_EQ(a->randomErrors[0].positions, 80u);

  SessionAnalysisOptions o;
  o.calibration.allowMissingPositions = true;
  const auto m = analyseSession(b.records(), o);
  ASSERT_TRUE(m && m->calibration);
  EXPECT_EQ(m->calibration->result.before.calibration.positionsMissing, 1u);
  EXPECT_NEAR(m->calibration->result.before.calibration.value(CalibParam::FocalLength), truth.focalPx, 1e-6);

  // Positions never reached are missing too.
  b.records().sequences[0].plannedPositions += 2;
  const auto u = analyseSession(b.records());
  ASSERT_TRUE(u);
  EXPECT_TRUE(listed(*u, "grid: calibration", "never reached"));
}

TEST(SessionAnalysis, ReferenceRevisitsGiveTheDriftAndTheCorrectionRemovesItFromAScan) {
  constexpr double kSlopeXPxPerS = 1e-4;  // 0.36 px/h
  constexpr double kSlopeYPxPerS = -5e-5;
  SessionBuilder b;  // 10 s per position
  b.drift({kSlopeXPxPerS, kSlopeYPxPerS});
  b.sequence("reference", "reference", analysis_kind::kNone);
  b.revisit();
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7});
  b.revisit();
  b.scan("center-y", ScanAxis::Inner, 0.0, 0.0, {0.04, -1.2});
  b.revisit();

  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_TRUE(a->drift);
  const DriftReport& d = *a->drift;
  ASSERT_EQ(d.points.size(), 3u);
  EXPECT_DOUBLE_EQ(d.outerDeg, 1.0);
  EXPECT_NEAR(d.slopeXPxPerHour, kSlopeXPxPerS * 3600.0, 1e-9);
  EXPECT_NEAR(d.slopeYPxPerHour, kSlopeYPxPerS * 3600.0, 1e-9);
  const double sessionS = d.points.back().timeS - d.points.front().timeS;
  EXPECT_NEAR(d.rangeXPx, kSlopeXPxPerS * sessionS, 1e-9);
  // 0.15 px within a 1490 s scan against 10 % of a 0.04 px amplitude.
  EXPECT_TRUE(d.matters);
  EXPECT_NE(d.assessment.find("matters for the fits"), std::string::npos) << d.assessment;
  const double uncorrected = scurve(*a, "center-x")->sine.model.amplitudePx;
  EXPECT_GT(std::abs(uncorrected - 0.05), 1e-3);

  SessionAnalysisOptions o;
  o.driftCorrected = true;
  const auto c = analyseSession(b.records(), o);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_NEAR(scurve(*c, "center-x")->sine.model.amplitudePx, 0.05, 1e-4);
  EXPECT_NEAR(scurve(*c, "center-y")->sine.model.amplitudePx, 0.04, 1e-4);
  EXPECT_LT(*scurve(*c, "center-x")->stdAfterPx, 1e-9);
}

TEST(SessionAnalysis, ASmallDriftDoesNotMatter) {
  SessionBuilder b(1.0);
  b.drift({1e-7, 0.0});
  b.sequence("reference", "reference", analysis_kind::kNone);
  b.revisit();
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7});
  b.revisit();
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a && a->drift);
  EXPECT_FALSE(a->drift->matters);
  EXPECT_NE(a->drift->assessment.find("does not matter"), std::string::npos) << a->drift->assessment;
}

TEST(SessionAnalysis, AnAbortedSessionIsAnalysedAsFarAsItGot) {
  SessionBuilder b;
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7});
  SequenceRecord& never = b.sequence("center-y", "scurve", analysis_kind::kSCurve);
  never.scannedAxis = ScanAxis::Inner;
  never.plannedPositions = 150;
  b.records().completed = false;
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_TRUE(listed(*a, "session", "aborted or interrupted"));
  EXPECT_TRUE(listed(*a, "center-y", "no measurement position produced a centroid"));
  ASSERT_EQ(a->scurves.size(), 1u);
  EXPECT_NEAR(a->scurves[0].sine.model.amplitudePx, 0.05, 1e-4);
  EXPECT_FALSE(a->centreModels);
}

TEST(SessionAnalysis, AScanShorterThanAPixelIsNotComputedAndTheRestStands) {
  SessionBuilder b;
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7})
      .scan("short", ScanAxis::Outer, 2.0, 0.0, {0.05, 0.7}, 20);
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->scurves.size(), 1u);
  EXPECT_TRUE(listed(*a, "short", "less than one pixel"));
}

TEST(SessionAnalysis, MalformedRecordsAreAnErrorNamingTheSequenceAndPosition) {
  SessionBuilder b;
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7})
      .scan("center-y", ScanAxis::Inner, 0.0, 0.0, {0.04, -1.2});
  const auto expectRefused = [&](const char* what) {
    const auto a = analyseSession(b.records());
    ASSERT_FALSE(a) << what;
    EXPECT_EQ(a.error().code, Errc::InvalidArgument);
    EXPECT_NE(a.error().message.find("'center-y'"), std::string::npos) << a.error().message;
    EXPECT_NE(a.error().message.find("position 7"), std::string::npos) << a.error().message;
    EXPECT_NE(a.error().message.find(what), std::string::npos) << a.error().message;
  };
  PositionRecord& p = b.records().sequences[1].positions[7];
  const PositionRecord good = p;
  p.stats.meanYPx = std::numeric_limits<double>::quiet_NaN();
  expectRefused("centroid");
  p = good;
  p.stats.stdXPx = -0.1;
  expectRefused("negative std");
  p = good;
  p.timeS = std::numeric_limits<double>::infinity();
  expectRefused("time");
  p = good;
  p.innerDeg = std::numeric_limits<double>::quiet_NaN();
  expectRefused("angle");
  p = good;
  EXPECT_TRUE(analyseSession(b.records()));
}

TEST(SessionAnalysis, AnUnknownTagIsListedAndNoneIsSkipped) {
  SessionBuilder b;
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7});
  b.records().sequences[0].analysis = "spiral";
  b.sequence("skipped", "scurve", analysis_kind::kNone);
  const auto a = analyseSession(b.records());
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_TRUE(a->scurves.empty());
  ASSERT_EQ(a->notComputed.size(), 1u);
  EXPECT_TRUE(listed(*a, "center-x", "unknown analysis tag 'spiral'"));
}

TEST(SessionAnalysis, BadOptionsAreRefused) {
  const SessionRecords empty = recordsOn(geometry());
  SessionAnalysisOptions o;
  EXPECT_TRUE(o.validate());
  o.harmonics = -1;
  EXPECT_FALSE(analyseSession(empty, o));
  o.harmonics = kMaxHarmonics + 1;
  EXPECT_FALSE(o.validate());
  o = {};
  o.folds = 1;
  EXPECT_NE(o.validate().error().message.find("folds"), std::string::npos);
  o = {};
  // 2 pi A >= 1: x = xm - delta(x) cannot be inverted.
  o.givenModel = ScurveModels{HarmonicModel::fromSine(SineModel{0.2, 0.0, 0.0}), HarmonicModel{}};
  EXPECT_NE(o.validate().error().message.find("given model along x"), std::string::npos);
  o = {};
  o.calibration.minPositions = 1;
  EXPECT_FALSE(o.validate());
  // A nominal geometry the records replace is not checked.
  o = {};
  o.calibration.nominal.focalPx = -1.0;
  EXPECT_TRUE(o.validate());
  o.calibrationNominalFromGeometry = false;
  EXPECT_FALSE(o.validate());
}

TEST(SessionAnalysis, ALargeSessionIsAnalysedWhole) {
  // 100 scans of 500 positions (50 000 positions) with revisits between them, drift-corrected.
  SessionBuilder b(1.0);
  b.drift({1e-6, 0.0});
  b.sequence("reference", "reference", analysis_kind::kNone);
  b.revisit();
  for (int i = 0; i < 100; ++i) {
    const double otherDeg = 0.1 * i;
    b.scan("scan-" + std::to_string(i), i % 2 == 0 ? ScanAxis::Outer : ScanAxis::Inner, 0.0, otherDeg,
           {0.05, 0.7, 0.0, 0.003}, 500, static_cast<std::uint64_t>(i + 1));
    b.revisit();
  }
  SessionAnalysisOptions o;
  o.driftCorrected = true;
  const auto a = analyseSession(b.records(), o);
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->scurves.size(), 100u);
  for (const ScurveScanResult& r : a->scurves) EXPECT_NEAR(r.sine.model.amplitudePx, 0.05, 0.002) << r.name;
  ASSERT_TRUE(a->fieldTable);
  EXPECT_EQ(a->fieldTable->rows.size(), 100u);
  ASSERT_TRUE(a->drift);
  EXPECT_EQ(a->drift->points.size(), 101u);
}

// ---------------------------------------------------------------------------------------------
// The streamed analysis (SessionAnalyser): the same figures as the whole records give.

// The session's records fed a sequence at a time, every scan's points taken by a sink.
using sb::testing::expectSameAnalysis;

struct Streamed {
  SessionAnalysis result;
  std::vector<ScurveScanResult> taken;
};
Streamed streamed(const SessionRecords& records, const SessionAnalysisOptions& options = {}) {
  std::vector<PositionRecord> references;
  for (const SequenceRecord& s : records.sequences)
    for (const PositionRecord& p : s.positions)
      if (p.role == PositionRole::Reference) references.push_back(p);
  SessionRecords facts = records;
  facts.sequences.clear();
  Streamed out;
  auto analyser = SessionAnalyser::create(std::move(facts), options, std::move(references),
                                          [&](const ScurveScanResult& scan) -> Status {
                                            out.taken.push_back(scan);
                                            return {};
                                          });
  EXPECT_TRUE(analyser) << analyser.error().describe();
  for (const SequenceRecord& s : records.sequences) {
    const auto added = analyser->add(s);
    EXPECT_TRUE(added) << added.error().describe();
  }
  auto result = analyser->finish();
  EXPECT_TRUE(result) << result.error().describe();
  out.result = std::move(*result);
  return out;
}

// Table 2 of the scans as fieldTable() makes it from all of them at once.
FieldTable wholeFieldTable(const SessionRecords& records, const SessionAnalysisOptions& options) {
  std::vector<ScanRecord> scans;
  for (const SequenceRecord& s : records.sequences) {
    if (s.analysis != analysis_kind::kSCurve) continue;
    const bool outer = *s.scannedAxis == ScanAxis::Outer;
    ScanRecord r{s.name, s.procedure, *s.scannedAxis, {}};
    for (const PositionRecord& p : s.positions)
      if (p.role == PositionRole::Measurement && p.stats.count > 0)
        r.positions.push_back(ScanPosition{outer ? p.outerDeg : p.innerDeg, outer ? p.innerDeg : p.outerDeg,
                                           outer ? p.stats.meanXPx : p.stats.meanYPx,
                                           outer ? p.stats.stdXPx : p.stats.stdYPx, p.stats.count});
    scans.push_back(std::move(r));
  }
  FieldTableOptions o;
  o.harmonics = options.harmonics;
  if (options.givenModel) {
    o.centreModelX = options.givenModel->x;
    o.centreModelY = options.givenModel->y;
  }
  return *fieldTable(scans, geometry(), o);
}

void expectTable2AsFieldTable(const SessionRecords& records, const SessionAnalysisOptions& options,
                              const std::string& order) {
  SCOPED_TRACE(order);
  const auto a = analyseSession(records, options);
  ASSERT_TRUE(a) << a.error().describe();
  ASSERT_TRUE(a->fieldTable);
  const FieldTable whole = wholeFieldTable(records, options);
  SessionAnalysis asWhole;
  asWhole.fieldTable = whole;
  SessionAnalysis got;
  got.fieldTable = a->fieldTable;
  expectSameAnalysis(asWhole, got);
  // fieldTable's entries, in its order, as one block of the session's.
  const auto from = std::find_if(a->notComputed.begin(), a->notComputed.end(), [&](const NotComputed& n) {
    return !whole.notComputed.empty() && n.what == whole.notComputed.front().what;
  });
  ASSERT_GE(static_cast<std::size_t>(a->notComputed.end() - from), whole.notComputed.size());
  for (std::size_t i = 0; i < whole.notComputed.size(); ++i) {
    EXPECT_EQ(from[static_cast<std::ptrdiff_t>(i)].what, whole.notComputed[i].what) << i;
    EXPECT_EQ(from[static_cast<std::ptrdiff_t>(i)].why, whole.notComputed[i].why) << i;
  }
}

TEST(SessionAnalyser, Table2AScanAtATimeIsFieldTableOfAllScansWhateverTheirOrder) {
  const Injected s{0.05, 0.7};
  const auto centreX = [&](SessionBuilder& b) { b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, s); };
  const auto centreY = [&](SessionBuilder& b) { b.scan("center-y", ScanAxis::Inner, 0.0, 0.0, s); };
  const auto fieldX = [&](SessionBuilder& b, int k) {
    b.scan("field-x-" + std::to_string(k), ScanAxis::Outer, 2.0 * k, 1.0, {0.04, 0.3 * k}, 150, 10 + k);
  };
  const auto fieldY = [&](SessionBuilder& b, int k) {
    b.scan("field-y-" + std::to_string(k), ScanAxis::Inner, 2.0 * k, -1.0, {0.03, 0.2 * k}, 150, 20 + k);
  };
  {
    SessionBuilder b;  // the paper's order: the centre first
    centreX(b);
    centreY(b);
    fieldX(b, 1);
    fieldY(b, 1);
    fieldX(b, 2);
    expectTable2AsFieldTable(b.records(), {}, "centre first");
  }
  SessionBuilder late;  // the field before the centre: those scans wait for it
  fieldX(late, 1);
  fieldY(late, 1);
  fieldX(late, 2);
  centreY(late);
  centreX(late);
  fieldY(late, 2);
  expectTable2AsFieldTable(late.records(), {}, "centre last");
  SessionAnalysisOptions harmonics;
  harmonics.harmonics = 2;
  expectTable2AsFieldTable(late.records(), harmonics, "centre last, 2 harmonics");
  SessionAnalysisOptions given;
  given.givenModel =
      ScurveModels{HarmonicModel::fromSine({0.05, 0.7, 0.0}), HarmonicModel::fromSine({0.05, 0.7, 0.0})};
  expectTable2AsFieldTable(late.records(), given, "centre last, a given model");
  {
    SessionBuilder b;  // no centre scan along y: its rows only at the end, without centre columns
    fieldY(b, 1);
    centreX(b);
    fieldY(b, 2);
    fieldX(b, 1);
    expectTable2AsFieldTable(b.records(), {}, "no centre along y");
  }
  {
    SessionBuilder b;  // a centre scan too short to fit: no centre model, the rows stand
    b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, s, 3);
    fieldX(b, 1);
    fieldX(b, 2);
    expectTable2AsFieldTable(b.records(), {}, "an unusable centre scan");
  }
}

// A session of every kind: scans, a scurve_2d-free grid, random positions, revisits and a drift.
SessionBuilder everyKind() {
  SessionBuilder b(30.0);
  b.drift({1e-5, -2e-5});
  b.scan("center-x", ScanAxis::Outer, 0.0, 0.0, {0.05, 0.7, 0.0, 0.003});
  b.revisit();
  b.scan("field-x-1", ScanAxis::Outer, 3.0, 1.0, {0.04, 0.5, 0.0, 0.003}, 150, 2);
  b.revisit();
  b.scan("center-y", ScanAxis::Inner, 0.0, 0.0, {0.05, 0.7, 0.0, 0.003}, 150, 3);
  const double stds[] = {0.002, 0.003, 0.004};
  const std::size_t counts[] = {20, 20, 1};
  b.randomPositions("random", stds, counts);
  b.revisit();
  b.grid("grid", chosenOptics(), {4});
  b.revisit();
  b.records().photometry = PhotometricParams{20000.0, 0.5, 10.0, 5.0};
  return b;
}

TEST(SessionAnalyser, FedASequenceAtATimeItGivesEveryFigureOfTheWholeRecordsAndTheSinkThePoints) {
  SessionBuilder b = everyKind();
  SessionAnalysisOptions plain;
  SessionAnalysisOptions corrected;
  corrected.driftCorrected = true;
  corrected.harmonics = 2;
  SessionAnalysisOptions linear;
  linear.method = TruthMethod::LinearFit;
  for (const auto* options : {&plain, &corrected, &linear}) {
    const auto whole = analyseSession(b.records(), *options);
    ASSERT_TRUE(whole) << whole.error().describe();
    const Streamed s = streamed(b.records(), *options);
    expectSameAnalysis(*whole, s.result, false);
    ASSERT_EQ(s.taken.size(), whole->scurves.size());
    SessionAnalysis taken = *whole;
    taken.scurves = s.taken;
    expectSameAnalysis(*whole, taken);  // the sink had every point
    for (const auto& scan : s.result.scurves) EXPECT_TRUE(scan.points.empty()) << scan.name;
  }
  const auto whole = analyseSession(b.records(), corrected);
  ASSERT_TRUE(whole->drift);
  EXPECT_EQ(whole->drift->points.size(), 4u);
}

TEST(SessionAnalyser, AMalformedSequenceStopsItWithTheWholeAnalysisMessage) {
  SessionBuilder b = everyKind();
  b.records().sequences[2].positions[5].stats.stdXPx = -1.0;
  const auto whole = analyseSession(b.records());
  ASSERT_FALSE(whole);
  SessionRecords facts = b.records();
  facts.sequences.clear();
  auto analyser = SessionAnalyser::create(std::move(facts));
  ASSERT_TRUE(analyser);
  EXPECT_TRUE(analyser->add(b.records().sequences[0]));
  EXPECT_TRUE(analyser->add(b.records().sequences[1]));
  const auto bad = analyser->add(b.records().sequences[2]);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message, whole.error().message);
  EXPECT_NE(bad.error().message.find("'center-y'"), std::string::npos) << bad.error().message;
  EXPECT_FALSE(analyser->add(b.records().sequences[3]));
  EXPECT_FALSE(analyser->finish());

  SessionAnalysisOptions badOptions;
  badOptions.folds = 1;
  EXPECT_FALSE(SessionAnalyser::create(recordsOn(geometry()), badOptions));
}

}  // namespace
}  // namespace sb::analysis
