#include "acquisition/plan.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "config_test_support.h"

namespace sb::acq {
namespace {

using ::testing::HasSubstr;

Plan planOf(const std::string& text, const BenchConfig& bench = defaultBenchConfig()) {
  const auto campaign = parseCampaignConfig(text, "plan.toml", bench);
  EXPECT_TRUE(campaign) << (campaign ? "" : campaign.error().describe());
  if (!campaign) return Plan{};
  const auto plan = expandPlan(*campaign, bench);
  EXPECT_TRUE(plan) << (plan ? "" : plan.error().describe());
  return plan ? *plan : Plan{};
}

Plan committedPlan(const char* file) {
  const auto campaign = loadCampaignConfig(testing::configsDir() / "campaigns" / file, defaultBenchConfig());
  EXPECT_TRUE(campaign) << (campaign ? "" : campaign.error().describe());
  if (!campaign) return Plan{};
  const auto plan = expandPlan(*campaign, defaultBenchConfig());
  EXPECT_TRUE(plan) << (plan ? "" : plan.error().describe());
  return plan ? *plan : Plan{};
}

bool onResolutionGrid(double deg) {
  const double steps = deg / kTurntableResolutionDeg;
  return std::fabs(steps - std::round(steps)) < 1e-6;
}

TEST(Plan, ScurveCenterXHas150PositionsStepped0p0004DegFromOneSide) {
  const Plan plan = committedPlan("scurve-center-x.toml");
  ASSERT_EQ(plan.sequences.size(), 1u);
  const PlannedSequence& seq = plan.sequences[0];
  EXPECT_EQ(seq.name, "center-x");
  EXPECT_EQ(seq.scannedAxis, devices::Axis::Outer);
  ASSERT_EQ(seq.positions.size(), 150u);
  EXPECT_EQ(plan.sampleCount(), 150 * 20);
  for (std::size_t i = 0; i < seq.positions.size(); ++i) {
    const PlannedPosition& p = seq.positions[i];
    EXPECT_EQ(p.ordinal, static_cast<int>(i));
    EXPECT_EQ(p.pointIndex, static_cast<int>(i));
    EXPECT_EQ(p.role, PositionRole::Measurement);
    EXPECT_NEAR(p.outerDeg, 0.0004 * static_cast<double>(i), 1e-12);
    EXPECT_EQ(p.innerDeg, 0.0);
    EXPECT_TRUE(onResolutionGrid(p.outerDeg));
    ASSERT_TRUE(p.approachOuterDeg.has_value());
    EXPECT_NEAR(*p.approachOuterDeg, p.outerDeg - 0.01, 1e-12);  // from below
    EXPECT_FALSE(p.approachInnerDeg.has_value());
    EXPECT_EQ(p.samples, 20);
    if (i > 0) {
      EXPECT_NEAR(p.outerDeg - seq.positions[i - 1].outerDeg, 0.0004, 1e-12);
    }
  }
  EXPECT_NEAR(seq.positions.back().outerDeg, 0.0596, 1e-12);  // 149 steps, about 3 px
  // The store's parameters are JSON that says what was scanned.
  const auto j = nlohmann::json::parse(seq.parametersJson);
  EXPECT_EQ(j.at("type"), "scurve");
  EXPECT_EQ(j.at("axis"), "outer");
  EXPECT_EQ(j.at("count"), 150);
  EXPECT_DOUBLE_EQ(j.at("step_deg").get<double>(), 0.0004);
  EXPECT_EQ(j.at("approach"), "positive");
}

TEST(Plan, ScurveCenterYScansTheInnerFrame) {
  const Plan plan = committedPlan("scurve-center-y.toml");
  ASSERT_EQ(plan.sequences.size(), 1u);
  const auto& positions = plan.sequences[0].positions;
  ASSERT_EQ(positions.size(), 150u);
  EXPECT_EQ(plan.sequences[0].scannedAxis, devices::Axis::Inner);
  for (const auto& p : positions) {
    EXPECT_EQ(p.outerDeg, 0.0);
    ASSERT_TRUE(p.approachInnerDeg.has_value());
    EXPECT_FALSE(p.approachOuterDeg.has_value());
  }
  EXPECT_NEAR(positions[1].innerDeg, 0.0004, 1e-12);
}

TEST(Plan, ScurveFieldRepeatsTheScanAtEveryFieldAngleWithReferenceRevisits) {
  const Plan plan = committedPlan("scurve-field.toml");
  const double fields[] = {0.0, 0.5, 2.0, 4.0, 6.0, 8.0};
  ASSERT_EQ(plan.sequences.size(), 6u);
  EXPECT_EQ(plan.measurementCount(), 6 * 150);
  // every_positions = 150: one revisit before each scan and one at the end.
  EXPECT_EQ(plan.referenceCount(), 7);
  for (std::size_t s = 0; s < 6; ++s) {
    const auto& seq = plan.sequences[s];
    EXPECT_EQ(seq.index, static_cast<int>(s));
    const auto& first = seq.positions[0];
    EXPECT_EQ(first.role, PositionRole::Reference);
    EXPECT_EQ(first.outerDeg, 0.0);
    EXPECT_EQ(first.pointIndex, static_cast<int>(s));
    const auto& m0 = seq.positions[1];
    EXPECT_EQ(m0.role, PositionRole::Measurement);
    EXPECT_NEAR(m0.outerDeg, fields[s], 1e-12);
    EXPECT_NEAR(seq.positions[150].outerDeg, fields[s] + 0.0596, 1e-12);
    const auto j = nlohmann::json::parse(seq.parametersJson);
    EXPECT_DOUBLE_EQ(j.at("field_outer_deg").get<double>(), fields[s]);
  }
  EXPECT_EQ(plan.sequences[1].name, "field-x@0.5deg");
  EXPECT_EQ(plan.sequences[5].positions.back().role, PositionRole::Reference);
  EXPECT_EQ(plan.sequences[5].positions.size(), 152u);
}

TEST(Plan, Scurve2dRepeatsTheScanAtStepsOfTheOtherAxis) {
  const Plan plan = committedPlan("scurve-2d.toml");
  ASSERT_EQ(plan.sequences.size(), 8u);
  EXPECT_EQ(plan.measurementCount(), 8 * 150);
  for (std::size_t s = 0; s < 8; ++s) {
    const auto& seq = plan.sequences[s];
    EXPECT_EQ(seq.name, "x-against-y@cross" + std::to_string(s));
    EXPECT_EQ(seq.analysis, analysis_tag::kSCurve2d);
    EXPECT_EQ(seq.scannedAxis, devices::Axis::Outer);
    ASSERT_EQ(seq.positions.size(), 150u);
    EXPECT_NEAR(seq.positions.front().outerDeg, 0.0, 1e-12);
    EXPECT_NEAR(seq.positions.back().outerDeg, 0.0596, 1e-12);
    for (const auto& p : seq.positions) EXPECT_NEAR(p.innerDeg, 0.0025 * static_cast<double>(s), 1e-12);
    const auto j = nlohmann::json::parse(seq.parametersJson);
    EXPECT_EQ(j.at("cross_index").get<int>(), static_cast<int>(s));
  }
}

TEST(Plan, Scurve2dRefusesACrossRangeOutsideTheLimits) {
  const std::string text =
      "[campaign]\nname = \"c\"\n[[procedure]]\ntype = \"scurve_2d\"\naxis = \"outer\"\ncross_start_deg = "
      "40.0\n"
      "cross_step_deg = 1.0\ncross_count = 64\n";
  const auto campaign = parseCampaignConfig(text, "plan.toml", defaultBenchConfig());
  ASSERT_FALSE(campaign);
  EXPECT_THAT(campaign.error().message, HasSubstr("cross_step_deg")) << campaign.error().message;
}

TEST(Plan, ReferenceIsRevisitedEveryNMeasurementPositions) {
  const Plan plan = planOf(R"(
[campaign]
name = "r"
[reference]
outer_deg = 1.0
inner_deg = -1.0
every_positions = 50
samples = 5
[[procedure]]
type = "scurve"
axis = "outer"
count = 150
)");
  ASSERT_EQ(plan.sequences.size(), 1u);
  const auto& positions = plan.sequences[0].positions;
  ASSERT_EQ(positions.size(), 154u);  // 150 + revisits before 0, 50, 100 and at the end
  std::vector<int> refOrdinals;
  for (const auto& p : positions) {
    if (p.role != PositionRole::Reference) continue;
    refOrdinals.push_back(p.ordinal);
    EXPECT_EQ(p.outerDeg, 1.0);
    EXPECT_EQ(p.innerDeg, -1.0);
    EXPECT_EQ(p.samples, 5);
  }
  EXPECT_EQ(refOrdinals, (std::vector<int>{0, 51, 102, 153}));
  EXPECT_EQ(positions[52].pointIndex, 50);
  EXPECT_EQ(plan.sampleCount(), 150 * 20 + 4 * 5);
}

TEST(Plan, CalibrationGridHas81PositionsEvery2Deg) {
  const Plan plan = committedPlan("calibration-grid.toml");
  ASSERT_EQ(plan.sequences.size(), 1u);
  const auto& positions = plan.sequences[0].positions;
  ASSERT_EQ(positions.size(), 81u);
  std::set<std::pair<long, long>> seen;
  for (const auto& p : positions) {
    EXPECT_GE(p.outerDeg, -8.0);
    EXPECT_LE(p.outerDeg, 8.0);
    EXPECT_GE(p.innerDeg, -8.0);
    EXPECT_LE(p.innerDeg, 8.0);
    EXPECT_NEAR(std::remainder(p.outerDeg, 2.0), 0.0, 1e-12);
    EXPECT_NEAR(std::remainder(p.innerDeg, 2.0), 0.0, 1e-12);
    seen.insert({std::lround(p.outerDeg), std::lround(p.innerDeg)});
    ASSERT_TRUE(p.approachOuterDeg && p.approachInnerDeg);
    EXPECT_NEAR(*p.approachOuterDeg, p.outerDeg - 0.05, 1e-12);
  }
  EXPECT_EQ(seen.size(), 81u);
  EXPECT_EQ(positions.front().outerDeg, -8.0);
  EXPECT_EQ(positions.front().innerDeg, -8.0);
  EXPECT_EQ(positions[1].innerDeg, -6.0);  // outer-major raster
  EXPECT_EQ(positions.back().outerDeg, 8.0);
  EXPECT_EQ(positions.back().innerDeg, 8.0);
}

TEST(Plan, RandomPositionsAreReproducibleAndInsideTheRectangle) {
  const Plan a = committedPlan("random-error.toml");
  const Plan b = committedPlan("random-error.toml");
  ASSERT_EQ(a.sequences.size(), 1u);
  const auto& pa = a.sequences[0].positions;
  const auto& pb = b.sequences[0].positions;
  ASSERT_EQ(pa.size(), 100u);
  double sumOuter = 0.0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i].outerDeg, pb[i].outerDeg);
    EXPECT_EQ(pa[i].innerDeg, pb[i].innerDeg);
    EXPECT_GE(pa[i].outerDeg, -9.0);
    EXPECT_LE(pa[i].outerDeg, 9.0);
    EXPECT_GE(pa[i].innerDeg, -9.0);
    EXPECT_LE(pa[i].innerDeg, 9.0);
    EXPECT_TRUE(onResolutionGrid(pa[i].outerDeg));
    EXPECT_EQ(pa[i].samples, 20);
    sumOuter += pa[i].outerDeg;
  }
  // Uniform on [-9, 9): the mean of 100 draws is within 4 sigma (sigma = 18/sqrt(12)/10 = 0.52).
  EXPECT_LT(std::fabs(sumOuter / 100.0), 2.1);
  // Spread over the rectangle, not stuck in a corner.
  const auto [lo, hi] = std::minmax_element(
      pa.begin(), pa.end(), [](const auto& x, const auto& y) { return x.innerDeg < y.innerDeg; });
  EXPECT_LT(lo->innerDeg, -6.0);
  EXPECT_GT(hi->innerDeg, 6.0);

  // Another seed, other positions.
  const Plan c = planOf(R"(
[campaign]
name = "c"
[[procedure]]
type = "random_positions"
count = 100
seed = 2014
outer_min_deg = -9.0
outer_max_deg = 9.0
inner_min_deg = -9.0
inner_max_deg = 9.0
)");
  ASSERT_EQ(c.sequences.size(), 1u);
  int same = 0;
  for (std::size_t i = 0; i < pa.size(); ++i)
    same += pa[i].outerDeg == c.sequences[0].positions[i].outerDeg ? 1 : 0;
  EXPECT_LT(same, 5);
}

TEST(Plan, PaperCampaignHoldsEveryProcedure) {
  const Plan plan = committedPlan("paper.toml");
  // random, center-x, center-y, 5 field scans, grid.
  ASSERT_EQ(plan.sequences.size(), 9u);
  EXPECT_EQ(plan.measurementCount(), 100 + 150 + 150 + 5 * 150 + 81);
  EXPECT_EQ(plan.referenceCount(), (plan.measurementCount() + 149) / 150 + 1);
}

TEST(Plan, SequenceAtATimeExpansionGivesExpandPlansSequencesInOrder) {
  // The paper campaign: five procedures, the field scans' reference revisits between sequences
  // and the last revisit at the end (added when the expansion finishes).
  const auto campaign =
      loadCampaignConfig(testing::configsDir() / "campaigns" / "paper.toml", defaultBenchConfig());
  ASSERT_TRUE(campaign) << campaign.error().describe();
  const Plan whole = committedPlan("paper.toml");
  std::size_t visited = 0;
  const auto streamed = forEachPlannedSequence(*campaign, [&](const PlannedSequence& seq) {
    ASSERT_LT(visited, whole.sequences.size());
    const PlannedSequence& expected = whole.sequences[visited++];
    EXPECT_EQ(seq.index, expected.index);
    EXPECT_EQ(seq.procedureIndex, expected.procedureIndex);
    EXPECT_EQ(seq.name, expected.name);
    EXPECT_EQ(seq.kind, expected.kind);
    EXPECT_EQ(seq.analysis, expected.analysis);
    EXPECT_EQ(seq.parametersJson, expected.parametersJson);
    ASSERT_EQ(seq.positions.size(), expected.positions.size()) << seq.name;
    for (std::size_t i = 0; i < seq.positions.size(); ++i) {
      const PlannedPosition& a = seq.positions[i];
      const PlannedPosition& b = expected.positions[i];
      EXPECT_TRUE(a.ordinal == b.ordinal && a.role == b.role && a.pointIndex == b.pointIndex &&
                  a.outerDeg == b.outerDeg && a.innerDeg == b.innerDeg &&
                  a.approachOuterDeg == b.approachOuterDeg && a.approachInnerDeg == b.approachInnerDeg &&
                  a.samples == b.samples)
          << seq.name << " position " << i;
    }
  });
  ASSERT_TRUE(streamed) << streamed.error().describe();
  EXPECT_EQ(visited, whole.sequences.size());
  EXPECT_GT(whole.referenceCount(), 0);
}

TEST(Plan, EverySequenceCarriesItsProcedureKindAndAnalysisTag) {
  const Plan plan = committedPlan("paper.toml");
  std::vector<std::string> kinds;
  std::vector<std::string> tags;
  for (const auto& seq : plan.sequences) {
    kinds.push_back(seq.kind);
    tags.push_back(seq.analysis);
    EXPECT_EQ(seq.scannedAxis.has_value(), seq.analysis == "scurve") << seq.name;
  }
  EXPECT_EQ(kinds,
            (std::vector<std::string>{"random_positions", "scurve", "scurve", "scurve_field", "scurve_field",
                                      "scurve_field", "scurve_field", "scurve_field", "grid"}));
  EXPECT_EQ(tags, (std::vector<std::string>{"random_error", "scurve", "scurve", "scurve", "scurve", "scurve",
                                            "scurve", "scurve", "grid"}));
}

TEST(Plan, AProcedureNotAnalysedHasTheNoneTag) {
  const Plan plan = planOf(R"(
[campaign]
name = "c"
[[procedure]]
type = "scurve"
axis = "outer"
count = 60
analyse = false
)");
  ASSERT_EQ(plan.sequences.size(), 1u);
  EXPECT_EQ(plan.sequences[0].analysis, "none");
  EXPECT_EQ(plan.sequences[0].kind, "scurve");
}

TEST(Plan, OutOfLimitsAnglesInAHandBuiltCampaignAreRefused) {
  CampaignConfig campaign;
  campaign.name = "hand";
  Procedure p;
  p.name = "edge";
  SCurveScan scan;
  scan.axis = devices::Axis::Inner;
  scan.startDeg = 89.99;
  scan.count = 150;
  p.spec = scan;
  campaign.procedures.push_back(p);
  const auto plan = expandPlan(campaign, defaultBenchConfig());
  ASSERT_FALSE(plan);
  EXPECT_EQ(plan.error().code, Errc::Config);
  EXPECT_THAT(plan.error().message,
              HasSubstr("sequence \"edge\" position 26: target inner angle 90.0004 deg is outside"));
}

TEST(Plan, ApproachIsNeededOnlyWhenArrivingFromTheWrongSide) {
  // Positive approach (from below, approach point at target - 0.01).
  EXPECT_FALSE(approachNeeded(0.0000, 0.0004, -0.0096));  // the next step up
  EXPECT_TRUE(approachNeeded(0.0596, 0.0000, -0.0100));   // back to the start from above
  EXPECT_FALSE(approachNeeded(0.0004, 0.0004, -0.0096));  // already there
  // Negative approach (from above).
  EXPECT_TRUE(approachNeeded(0.0, 0.0004, 0.0104));
  EXPECT_FALSE(approachNeeded(1.0, 0.0004, 0.0104));
}

TEST(Plan, TrapezoidMoveTimeMatchesTheHandComputation) {
  devices::MotionProfile profile;  // 10 deg/s, 50 deg/s^2
  // Long move: accelerate 0.2 s over 1 deg, cruise 18 deg in 1.8 s, brake 0.2 s: 2.2 s.
  EXPECT_NEAR(trapezoidMoveTime(20.0, profile).count(), 2.2, 1e-12);
  EXPECT_NEAR(trapezoidMoveTime(-20.0, profile).count(), 2.2, 1e-12);
  // Short move, triangular: 2 sqrt(d / a).
  EXPECT_NEAR(trapezoidMoveTime(0.0004, profile).count(), 2.0 * std::sqrt(0.0004 / 50.0), 1e-15);
  // At v^2/a = 2 deg both formulas meet: 0.4 s.
  EXPECT_NEAR(trapezoidMoveTime(2.0, profile).count(), 0.4, 1e-12);
  EXPECT_EQ(trapezoidMoveTime(0.0, profile).count(), 0.0);
}

TEST(Plan, DurationEstimateMatchesTheHandComputation) {
  const Plan plan = planOf(R"(
[campaign]
name = "d"
[settling]
extra_settle_ms = 500
discard_early_exposures = true
[[procedure]]
type = "scurve"
axis = "outer"
count = 3
samples = 5
approach = "positive"
overshoot_deg = 0.01
analyse = false
)");
  const BenchConfig bench = defaultBenchConfig();  // 5 Hz, dwell 200 ms, 10 deg/s, 50 deg/s^2, settle 2 s
  const DurationEstimate e = estimateDuration(plan, bench);
  // Legs: (0,0) -> approach -0.01 -> 0 (first position, side unknown), then two 0.0004 steps up.
  const double detour = 2.0 * std::sqrt(0.01 / 50.0);
  const double step = 2.0 * std::sqrt(0.0004 / 50.0);
  EXPECT_EQ(e.moves, 4);
  EXPECT_NEAR(e.moving.count(), 2 * detour + 2 * step, 1e-12);
  EXPECT_NEAR(e.dwell.count(), 4 * 0.2, 1e-12);
  EXPECT_NEAR(e.settling.count(), 3 * 0.5, 1e-12);
  EXPECT_NEAR(e.sampling.count(), 3 * (5 + 1) * 0.2, 1e-12);  // one frame lost to the settle instant
  EXPECT_NEAR(e.starSimulator.count(), 2.0, 1e-12);
  EXPECT_NEAR(e.total().count(), 2 * detour + 2 * step + 0.8 + 1.5 + 3.6 + 2.0, 1e-12);
}

TEST(Plan, DurationOfTheCenterScanIsAboutTenMinutes) {
  const Plan plan = committedPlan("scurve-center-x.toml");
  const DurationEstimate e = estimateDuration(plan, defaultBenchConfig());
  // 150 x (0.2 dwell + 0.5 settle + 21 x 0.2 frames) + a short detour + 2 s = 737 s.
  EXPECT_NEAR(e.total().count(), 150 * (0.2 + 0.5 + 21 * 0.2) + 2.0 + 0.2 + 2 * 0.0283 + 149 * 0.00566, 0.01);
  EXPECT_EQ(e.moves, 151);
}

TEST(Plan, DescribePlanSummarisesTheCampaign) {
  const Plan plan = committedPlan("paper.toml");
  const std::string text = describePlan(plan, defaultBenchConfig());
  EXPECT_THAT(text, HasSubstr("Campaign \"paper\""));
  EXPECT_THAT(text, HasSubstr("scurve \"center-x\": outer from 0 deg by 0.0004 deg x 150 positions"));
  EXPECT_THAT(text, HasSubstr("grid \"calibration\""));
  EXPECT_THAT(text, HasSubstr("random_positions \"random-error\": 100 positions, seed 2013"));
  EXPECT_THAT(text, HasSubstr("field-x@8deg: 150 positions"));
  EXPECT_THAT(text, HasSubstr("Estimated duration: "));
  EXPECT_THAT(text, HasSubstr(std::to_string(plan.sampleCount()) + " samples"));
}

TEST(Plan, FormatDuration) {
  EXPECT_EQ(formatDuration(std::chrono::duration<double>(12.54)), "12.5 s");
  EXPECT_EQ(formatDuration(std::chrono::duration<double>(200.0)), "3 min 20 s");
  EXPECT_EQ(formatDuration(std::chrono::duration<double>(3725.0)), "1 h 02 min 05 s");
}

}  // namespace
}  // namespace sb::acq
