#pragma once
// Every figure of two session analyses compared with EXPECT_EQ, to the bit: the streamed analysis
// (analysis::SessionAnalyser fed a sequence at a time) against the analysis of the whole records.

#include <gtest/gtest.h>

#include <string>

#include "analysis/session_analysis.h"

namespace sb::testing {

inline void expectSameModel(const analysis::HarmonicModel& a, const analysis::HarmonicModel& b,
                            const std::string& where) {
  EXPECT_EQ(a.offsetPx, b.offsetPx) << where;
  EXPECT_EQ(a.cosPx, b.cosPx) << where;
  EXPECT_EQ(a.sinPx, b.sinPx) << where;
}

inline void expectSameCalibration(const analysis::CalibrationAssessment& a,
                                  const analysis::CalibrationAssessment& b, const std::string& where) {
  const auto& ca = a.calibration;
  const auto& cb = b.calibration;
  EXPECT_EQ(ca.usable, cb.usable) << where;
  EXPECT_EQ(ca.reason, cb.reason) << where;
  EXPECT_EQ(ca.params.focalPx, cb.params.focalPx) << where;
  EXPECT_EQ(ca.params.distortion.k1, cb.params.distortion.k1) << where;
  EXPECT_EQ(ca.params.mountZDeg, cb.params.mountZDeg) << where;
  EXPECT_EQ(ca.rmsResidualPx, cb.rmsResidualPx) << where;
  EXPECT_EQ(ca.rmsResidualXPx, cb.rmsResidualXPx) << where;
  EXPECT_EQ(ca.rmsResidualYPx, cb.rmsResidualYPx) << where;
  EXPECT_EQ(ca.residualVariance, cb.residualVariance) << where;
  EXPECT_EQ(ca.iterations, cb.iterations) << where;
  EXPECT_EQ(ca.conditionNumber, cb.conditionNumber) << where;
  EXPECT_EQ(ca.positionsUsed, cb.positionsUsed) << where;
  EXPECT_EQ(ca.positionsMissing, cb.positionsMissing) << where;
  ASSERT_EQ(ca.residuals.size(), cb.residuals.size()) << where;
  for (std::size_t i = 0; i < ca.residuals.size(); ++i) {
    EXPECT_EQ(ca.residuals[i].dxPx, cb.residuals[i].dxPx) << where << " residual " << i;
    EXPECT_EQ(ca.residuals[i].dyPx, cb.residuals[i].dyPx) << where << " residual " << i;
    EXPECT_EQ(ca.residuals[i].present, cb.residuals[i].present) << where << " residual " << i;
  }
  ASSERT_EQ(a.accuracy.has_value(), b.accuracy.has_value()) << where;
  if (!a.accuracy) return;
  EXPECT_EQ(a.accuracy->rms.totalArcsec, b.accuracy->rms.totalArcsec) << where;
  ASSERT_EQ(a.accuracy->perPosition.size(), b.accuracy->perPosition.size()) << where;
  for (std::size_t i = 0; i < a.accuracy->perPosition.size(); ++i) {
    EXPECT_EQ(a.accuracy->perPosition[i].xArcsec, b.accuracy->perPosition[i].xArcsec) << where << " " << i;
    EXPECT_EQ(a.accuracy->perPosition[i].yArcsec, b.accuracy->perPosition[i].yArcsec) << where << " " << i;
  }
}

// `points`: whether the scans' per-position points are compared too (a sink may have taken b's).
inline void expectSameAnalysis(const analysis::SessionAnalysis& a, const analysis::SessionAnalysis& b,
                               bool points = true) {
  ASSERT_EQ(a.scurves.size(), b.scurves.size());
  for (std::size_t i = 0; i < a.scurves.size(); ++i) {
    const auto& x = a.scurves[i];
    const auto& y = b.scurves[i];
    const std::string w = "scan " + x.name;
    EXPECT_EQ(x.ordinal, y.ordinal) << w;
    EXPECT_EQ(x.name, y.name) << w;
    EXPECT_EQ(x.procedure, y.procedure) << w;
    EXPECT_EQ(x.scannedAxis, y.scannedAxis) << w;
    EXPECT_EQ(x.positions, y.positions) << w;
    EXPECT_EQ(x.outerDeg, y.outerDeg) << w;
    EXPECT_EQ(x.innerDeg, y.innerDeg) << w;
    EXPECT_EQ(x.fieldAngleDeg, y.fieldAngleDeg) << w;
    EXPECT_EQ(x.scalePxPerDeg, y.scalePxPerDeg) << w;
    EXPECT_EQ(x.spanPx, y.spanPx) << w;
    EXPECT_EQ(x.peakToPeakPx, y.peakToPeakPx) << w;
    EXPECT_EQ(x.sine.model.amplitudePx, y.sine.model.amplitudePx) << w;
    EXPECT_EQ(x.sine.model.phaseRad, y.sine.model.phaseRad) << w;
    EXPECT_EQ(x.sine.model.offsetPx, y.sine.model.offsetPx) << w;
    EXPECT_EQ(x.sine.amplitudeSePx, y.sine.amplitudeSePx) << w;
    EXPECT_EQ(x.sine.phaseSeRad, y.sine.phaseSeRad) << w;
    EXPECT_EQ(x.sine.offsetSePx, y.sine.offsetSePx) << w;
    EXPECT_EQ(x.phaseEq16Rad, y.phaseEq16Rad) << w;
    EXPECT_EQ(x.offsetEq16Px, y.offsetEq16Px) << w;
    ASSERT_EQ(x.harmonic.has_value(), y.harmonic.has_value()) << w;
    if (x.harmonic) expectSameModel(x.harmonic->model, y.harmonic->model, w + " harmonic");
    ASSERT_EQ(x.outOfSample.has_value(), y.outOfSample.has_value()) << w;
    if (x.outOfSample) {
      EXPECT_EQ(x.outOfSample->inSampleRmsPx, y.outOfSample->inSampleRmsPx) << w;
      EXPECT_EQ(x.outOfSample->outOfSampleRmsPx, y.outOfSample->outOfSampleRmsPx) << w;
    }
    expectSameModel(x.model, y.model, w);
    EXPECT_EQ(x.stdBeforePx, y.stdBeforePx) << w;
    EXPECT_EQ(x.stdAfterPx, y.stdAfterPx) << w;
    EXPECT_EQ(x.improvementPct, y.improvementPct) << w;
    EXPECT_EQ(x.stdAfterGivenModelPx, y.stdAfterGivenModelPx) << w;
    EXPECT_EQ(x.improvementGivenModelPct, y.improvementGivenModelPct) << w;
    EXPECT_EQ(x.fitUsable, y.fitUsable) << w;
    EXPECT_EQ(x.fitNote, y.fitNote) << w;
    if (!points) continue;
    ASSERT_EQ(x.points.size(), y.points.size()) << w;
    for (std::size_t k = 0; k < x.points.size(); ++k) {
      const auto& p = x.points[k];
      const auto& q = y.points[k];
      EXPECT_EQ(p.ordinal, q.ordinal) << w << " point " << k;
      EXPECT_EQ(p.commandedDeg, q.commandedDeg) << w << " point " << k;
      EXPECT_EQ(p.truePx, q.truePx) << w << " point " << k;
      EXPECT_EQ(p.trueSubPixel, q.trueSubPixel) << w << " point " << k;
      EXPECT_EQ(p.measuredPx, q.measuredPx) << w << " point " << k;
      EXPECT_EQ(p.errorPx, q.errorPx) << w << " point " << k;
      EXPECT_EQ(p.fittedPx, q.fittedPx) << w << " point " << k;
      EXPECT_EQ(p.compensatedErrorPx, q.compensatedErrorPx) << w << " point " << k;
      EXPECT_EQ(p.compensatedGivenModelErrorPx, q.compensatedGivenModelErrorPx) << w << " point " << k;
    }
  }

  ASSERT_EQ(a.fieldTable.has_value(), b.fieldTable.has_value());
  if (a.fieldTable) {
    ASSERT_EQ(a.fieldTable->rows.size(), b.fieldTable->rows.size());
    for (std::size_t i = 0; i < a.fieldTable->rows.size(); ++i) {
      const auto& x = a.fieldTable->rows[i];
      const auto& y = b.fieldTable->rows[i];
      const std::string w = "Table 2 row " + x.name;
      EXPECT_EQ(x.name, y.name) << w;
      EXPECT_EQ(x.procedure, y.procedure) << w;
      EXPECT_EQ(x.axis, y.axis) << w;
      EXPECT_EQ(x.centre, y.centre) << w;
      EXPECT_EQ(x.outerDeg, y.outerDeg) << w;
      EXPECT_EQ(x.innerDeg, y.innerDeg) << w;
      EXPECT_EQ(x.fieldAngleDeg, y.fieldAngleDeg) << w;
      EXPECT_EQ(x.stdBeforePx, y.stdBeforePx) << w;
      EXPECT_EQ(x.stdAfterCentreModelPx, y.stdAfterCentreModelPx) << w;
      EXPECT_EQ(x.improvementCentreModelPct, y.improvementCentreModelPct) << w;
      EXPECT_EQ(x.stdAfterOwnModelPx, y.stdAfterOwnModelPx) << w;
      EXPECT_EQ(x.improvementOwnModelPct, y.improvementOwnModelPct) << w;
    }
  }

  ASSERT_EQ(a.scurve2d.size(), b.scurve2d.size());
  for (std::size_t i = 0; i < a.scurve2d.size(); ++i) {
    const auto& x = a.scurve2d[i];
    const auto& y = b.scurve2d[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.amplitudeMinPx, y.amplitudeMinPx) << x.name;
    EXPECT_EQ(x.amplitudeMaxPx, y.amplitudeMaxPx) << x.name;
    EXPECT_EQ(x.phaseSpreadRad, y.phaseSpreadRad) << x.name;
    EXPECT_EQ(x.holds, y.holds) << x.name;
    EXPECT_EQ(x.assessment, y.assessment) << x.name;
    ASSERT_EQ(x.rows.size(), y.rows.size()) << x.name;
    for (std::size_t k = 0; k < x.rows.size(); ++k) {
      const auto& r = x.rows[k];
      const auto& s = y.rows[k];
      EXPECT_EQ(r.name, s.name);
      EXPECT_EQ(r.crossDeg, s.crossDeg) << r.name;
      EXPECT_EQ(r.crossSubPixel, s.crossSubPixel) << r.name;
      EXPECT_EQ(r.amplitudePx, s.amplitudePx) << r.name;
      EXPECT_EQ(r.phaseRad, s.phaseRad) << r.name;
      EXPECT_EQ(r.stdBeforePx, s.stdBeforePx) << r.name;
      EXPECT_EQ(r.stdAfterOwnModelPx, s.stdAfterOwnModelPx) << r.name;
      EXPECT_EQ(r.stdAfterFirstModelPx, s.stdAfterFirstModelPx) << r.name;
      EXPECT_EQ(r.oneDimensionalHolds, s.oneDimensionalHolds) << r.name;
    }
  }

  ASSERT_EQ(a.randomErrors.size(), b.randomErrors.size());
  for (std::size_t i = 0; i < a.randomErrors.size(); ++i) {
    const auto& x = a.randomErrors[i];
    const auto& y = b.randomErrors[i];
    EXPECT_EQ(x.ordinal, y.ordinal);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.positions, y.positions) << x.name;
    EXPECT_EQ(x.xPx, y.xPx) << x.name;
    EXPECT_EQ(x.yPx, y.yPx) << x.name;
    ASSERT_EQ(x.bound.has_value(), y.bound.has_value()) << x.name;
    if (x.bound) {
      EXPECT_EQ(x.bound->boundXPx, y.bound->boundXPx) << x.name;
      EXPECT_EQ(x.bound->ratioY, y.bound->ratioY) << x.name;
    }
  }

  ASSERT_EQ(a.calibration.has_value(), b.calibration.has_value());
  if (a.calibration) {
    const auto& x = *a.calibration;
    const auto& y = *b.calibration;
    EXPECT_EQ(x.ordinal, y.ordinal);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.modelSource, y.modelSource);
    expectSameCalibration(x.result.before, y.result.before, "calibration before");
    ASSERT_EQ(x.result.after.has_value(), y.result.after.has_value());
    if (x.result.after) expectSameCalibration(*x.result.after, *y.result.after, "calibration after");
    ASSERT_EQ(x.positions.size(), y.positions.size());
    for (std::size_t k = 0; k < x.positions.size(); ++k) {
      EXPECT_EQ(x.positions[k].ordinal, y.positions[k].ordinal) << k;
      EXPECT_EQ(x.positions[k].timeS, y.positions[k].timeS) << k;
      EXPECT_EQ(x.positions[k].stats.meanXPx, y.positions[k].stats.meanXPx) << k;
      EXPECT_EQ(x.positions[k].stats.meanYPx, y.positions[k].stats.meanYPx) << k;
    }
  }

  ASSERT_EQ(a.drift.has_value(), b.drift.has_value());
  if (a.drift) {
    EXPECT_EQ(a.drift->rangeXPx, b.drift->rangeXPx);
    EXPECT_EQ(a.drift->rangeYPx, b.drift->rangeYPx);
    EXPECT_EQ(a.drift->slopeXPxPerHour, b.drift->slopeXPxPerHour);
    EXPECT_EQ(a.drift->slopeYPxPerHour, b.drift->slopeYPxPerHour);
    EXPECT_EQ(a.drift->matters, b.drift->matters);
    EXPECT_EQ(a.drift->assessment, b.drift->assessment);
    ASSERT_EQ(a.drift->points.size(), b.drift->points.size());
    for (std::size_t k = 0; k < a.drift->points.size(); ++k) {
      EXPECT_EQ(a.drift->points[k].timeS, b.drift->points[k].timeS) << k;
      EXPECT_EQ(a.drift->points[k].xPx, b.drift->points[k].xPx) << k;
      EXPECT_EQ(a.drift->points[k].yPx, b.drift->points[k].yPx) << k;
    }
  }

  ASSERT_EQ(a.notComputed.size(), b.notComputed.size());
  for (std::size_t i = 0; i < a.notComputed.size(); ++i) {
    EXPECT_EQ(a.notComputed[i].what, b.notComputed[i].what) << i;
    EXPECT_EQ(a.notComputed[i].why, b.notComputed[i].why) << i;
  }
  ASSERT_EQ(a.centreModels.has_value(), b.centreModels.has_value());
  if (a.centreModels) {
    expectSameModel(a.centreModels->x, b.centreModels->x, "centre model x");
    expectSameModel(a.centreModels->y, b.centreModels->y, "centre model y");
  }
  EXPECT_EQ(a.centreModelNames, b.centreModelNames);
}

}  // namespace sb::testing
