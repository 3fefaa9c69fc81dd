// The analysis runs of schema v3: a run and its points stored in one transaction and read back
// value for value, refusals that name the row, and a read-only store that refuses to write.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "db/store.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::exampleSession;
using testing::TempDir;

// Points of a known pattern: every value distinct, so a swapped column shows.
ScurvePointRow scurvePoint(SequenceId sequence, std::int64_t ordinal) {
  const double k = static_cast<double>(ordinal);
  ScurvePointRow p{sequence,
                   ordinal,
                   0.0004 * k,
                   511.5 + 0.02 * k,
                   std::fmod(0.5 + 0.02 * k, 1.0),
                   511.5 + 0.02 * k + 0.01,
                   0.01 + 1e-4 * k,
                   0.0098 + 1e-4 * k,
                   2e-4 - 1e-5 * k,
                   std::nullopt};
  if (ordinal % 2 == 1) p.compensatedGivenModelErrorPx = 3e-4 * k;
  return p;
}

GridPointRow gridPoint(SequenceId sequence, std::int64_t ordinal, bool after) {
  const double k = static_cast<double>(ordinal);
  GridPointRow p{sequence, ordinal,  -8.0 + 2.0 * k, 4.0 - k,      0.01 * k,     -0.02 * k,
                 1.5 + k,  -2.5 + k, std::nullopt,   std::nullopt, std::nullopt, std::nullopt};
  if (after) {
    p.residualAfterXPx = 0.005 * k;
    p.residualAfterYPx = -0.004 * k;
    p.accuracyAfterXArcsec = 1.0 + 0.5 * k;
    p.accuracyAfterYArcsec = -1.0 + 0.5 * k;
  }
  return p;
}

AnalysisRunRecord exampleRun(std::string modelSource = "") {
  AnalysisRunRecord run;
  run.softwareVersion = "starbench 0.3.0";
  run.optionsJson = R"({"method":"optics","harmonics":0})";
  run.resultJson = R"({"schema":2,"session":1})";
  run.resultSchema = 2;
  run.modelSource = std::move(modelSource);
  return run;
}

class AnalysisRuns : public ::testing::Test {
 protected:
  AnalysisRuns() : store_(std::move(*Store::open(dir_.file("bench.db")))) {
    session_ = *store_.createSession(exampleSession());
    scan_ = *store_.addSequence({session_, 0, "center-x", "outer", "{}"});
    grid_ = *store_.addSequence({session_, 1, "grid", "both", "{}"});
  }

  TempDir dir_;
  Store store_;
  SessionId session_ = 0;
  SequenceId scan_ = 0;
  SequenceId grid_ = 0;
};

TEST_F(AnalysisRuns, ARunAndItsPointsComeBackValueForValue) {
  std::vector<ScurvePointRow> scurve;
  for (int k = 0; k < 6; ++k) scurve.push_back(scurvePoint(scan_, k));
  std::vector<GridPointRow> grid;
  for (int k = 0; k < 4; ++k) grid.push_back(gridPoint(grid_, k, k != 2));
  AnalysisRunRecord run = exampleRun("models/ss1-centre.json");
  run.createdUtc = "2026-12-20T08:00:00.000Z";
  auto id = store_.addAnalysisRun(session_, run, scurve, grid);
  ASSERT_TRUE(id) << id.error().describe();

  auto runs = store_.analysisRuns(session_);
  ASSERT_TRUE(runs) << runs.error().describe();
  ASSERT_EQ(runs->size(), 1u);
  const AnalysisRunRecord& back = (*runs)[0];
  EXPECT_EQ(back.id, *id);
  EXPECT_EQ(back.sessionId, session_);
  EXPECT_EQ(back.createdUtc, run.createdUtc);
  EXPECT_EQ(back.softwareVersion, run.softwareVersion);
  EXPECT_EQ(back.optionsJson, run.optionsJson);
  EXPECT_EQ(back.resultJson, run.resultJson);
  EXPECT_EQ(back.resultSchema, 2);
  EXPECT_EQ(back.modelSource, "models/ss1-centre.json");

  auto points = store_.analysisRunPoints(*id);
  ASSERT_TRUE(points) << points.error().describe();
  EXPECT_EQ(points->scurve, scurve);  // absent optional values come back absent
  EXPECT_EQ(points->grid, grid);
  EXPECT_EQ(store_.summary(session_)->analysisRuns, 1);
}

TEST_F(AnalysisRuns, RunsOfASessionComeOldestFirstAndPointsBelongToTheirRun) {
  const std::vector<ScurvePointRow> first{scurvePoint(scan_, 0), scurvePoint(scan_, 1)};
  const std::vector<ScurvePointRow> second{scurvePoint(scan_, 5)};
  const auto a = store_.addAnalysisRun(session_, exampleRun(), first, {});
  const auto b = store_.addAnalysisRun(session_, exampleRun("given.json"), second, {});
  ASSERT_TRUE(a && b);
  const SessionId other = *store_.createSession(exampleSession());
  ASSERT_TRUE(store_.addAnalysisRun(other, exampleRun(), {}, {}));

  auto runs = store_.analysisRuns(session_);
  ASSERT_EQ(runs->size(), 2u);
  EXPECT_EQ((*runs)[0].id, *a);
  EXPECT_EQ((*runs)[1].id, *b);                 // newest last
  EXPECT_FALSE((*runs)[0].createdUtc.empty());  // defaulted to now
  EXPECT_EQ((*runs)[1].modelSource, "given.json");
  EXPECT_EQ(store_.analysisRunPoints(*a)->scurve, first);
  EXPECT_EQ(store_.analysisRunPoints(*b)->scurve, second);
  EXPECT_TRUE(store_.analysisRunPoints(*b)->grid.empty());
  EXPECT_EQ(store_.analysisRuns(other)->size(), 1u);
}

TEST_F(AnalysisRuns, ABadRowRefusesTheWholeRunNamingTheRow) {
  std::vector<ScurvePointRow> scurve{scurvePoint(scan_, 0), scurvePoint(scan_, 1), scurvePoint(scan_, 2)};
  scurve[2].fittedPx = std::numeric_limits<double>::quiet_NaN();
  auto refused = store_.addAnalysisRun(session_, exampleRun(), scurve, {});
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::InvalidArgument);
  const std::string row = "S-curve point row 2 (sequence id " + std::to_string(scan_) + ", position 2)";
  EXPECT_NE(refused.error().message.find(row + ": fitted_px = nan is not finite"), std::string::npos)
      << refused.error().message;
  EXPECT_TRUE(store_.analysisRuns(session_)->empty());  // nothing of it was stored

  scurve[2] = scurvePoint(scan_, 2);
  scurve[1].trueSubPixel = 1.0;
  refused = store_.addAnalysisRun(session_, exampleRun(), scurve, {});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("true_subpixel = 1 is outside [0, 1)"), std::string::npos);

  scurve[1] = scurvePoint(scan_, 0);  // the same position twice
  refused = store_.addAnalysisRun(session_, exampleRun(), scurve, {});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("a second row for the same position"), std::string::npos);

  GridPointRow grid = gridPoint(grid_, 0, true);
  grid.accuracyAfterYArcsec = std::numeric_limits<double>::infinity();
  refused = store_.addAnalysisRun(session_, exampleRun(), {}, std::span(&grid, 1));
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("grid point row 0"), std::string::npos);
  EXPECT_NE(refused.error().message.find("accuracy_after_y_arcsec = inf is not finite"), std::string::npos);
  EXPECT_TRUE(store_.analysisRuns(session_)->empty());
}

TEST_F(AnalysisRuns, RefusesJsonSchemaSessionAndSequencesThatAreNotRight) {
  AnalysisRunRecord run = exampleRun();
  run.resultJson = "{\"schema\":";
  auto refused = store_.addAnalysisRun(session_, run, {}, {});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("result_json is not valid JSON"), std::string::npos);
  run = exampleRun();
  run.optionsJson = "";
  EXPECT_NE(
      store_.addAnalysisRun(session_, run, {}, {}).error().message.find("options_json is not valid JSON"),
      std::string::npos);
  run = exampleRun();
  run.resultSchema = 0;
  EXPECT_NE(store_.addAnalysisRun(session_, run, {}, {}).error().message.find("result schema 0 is not >= 1"),
            std::string::npos);
  EXPECT_EQ(store_.addAnalysisRun(99, exampleRun(), {}, {}).error().code, Errc::NotFound);

  // A sequence of another session.
  const SessionId other = *store_.createSession(exampleSession());
  const SequenceId foreign = *store_.addSequence({other, 0, "center-x", "outer", "{}"});
  const ScurvePointRow point = scurvePoint(foreign, 0);
  refused = store_.addAnalysisRun(session_, exampleRun(), std::span(&point, 1), {});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("the sequence is not in this session"), std::string::npos);
  EXPECT_TRUE(store_.analysisRuns(session_)->empty());
  EXPECT_EQ(store_.analysisRunPoints(12345).error().code, Errc::NotFound);
}

TEST_F(AnalysisRuns, AReadOnlyStoreReadsRunsButRefusesToAddOne) {
  const ScurvePointRow point = scurvePoint(scan_, 0);
  ASSERT_TRUE(store_.addAnalysisRun(session_, exampleRun(), std::span(&point, 1), {}));
  auto reader = Store::openReadOnly(dir_.file("bench.db"));
  ASSERT_TRUE(reader) << reader.error().describe();
  ASSERT_EQ(reader->analysisRuns(session_)->size(), 1u);
  auto refused = reader->addAnalysisRun(session_, exampleRun(), std::span(&point, 1), {});
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::Permission);
  EXPECT_NE(refused.error().message.find("opened read-only: cannot add an analysis run"), std::string::npos)
      << refused.error().message;
  EXPECT_EQ(reader->analysisRuns(session_)->size(), 1u);
}

}  // namespace
}  // namespace sb::db
