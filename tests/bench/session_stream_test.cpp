// `starbench analyse` reads and analyses a stored session one sequence at a time
// (analyseStoredSession over acq::streamStoredSessionRecords and analysis::SessionAnalyser): on the
// paper campaign run on the embedded bench, every figure is the one the whole records give
// (readStoredSessionRecords, then analyseSession), to the bit, and so is the printed JSON.

#include <gtest/gtest.h>

#include <string>

#include "acquisition/session_records.h"
#include "bench/program_test_support.h"
#include "db/store.h"
#include "devices/sim/sensor_photometry.h"
#include "session_analysis_output.h"
#include "session_analysis_run.h"
#include "support/session_analysis_equal.h"
#include "wiring.h"

namespace sb::app {
namespace {

using sb::testing::expectSameAnalysis;
using sb::testing::Workdir;

TEST(StreamedSessionAnalysis, ThePaperCampaignStreamedIsTheWholeRecordsAnalysisToTheBit) {
  Workdir dir;
  const auto campaign = (sb::testing::sourceDir() / "configs/campaigns/paper.toml").string();
  const auto run = sb::testing::runProgram(dir, {"run", campaign, "--db", "paper.sqlite", "--quiet"});
  ASSERT_EQ(run.exitCode, 0) << run.err;
  auto store = db::Store::openReadOnly(dir.file("paper.sqlite").string());
  ASSERT_TRUE(store) << store.error().describe();
  const db::SessionId session = 1;
  auto record = store->session(session);
  ASSERT_TRUE(record) << record.error().describe();
  auto bench = storedBench(record->info.benchFileName, record->info.benchText, record->info.softwareVersion);
  ASSERT_TRUE(bench) << bench.error().describe();
  auto records = acq::readStoredSessionRecords(*store, session, *bench, devices::sim::onAxisPhotometry);
  ASSERT_TRUE(records) << records.error().describe();

  AnalysisCliOptions plain;
  AnalysisCliOptions corrected;
  corrected.driftCorrected = true;
  corrected.harmonics = 3;
  for (const auto* cli : {&plain, &corrected}) {
    SCOPED_TRACE(cli->driftCorrected ? "--drift-corrected --harmonics 3" : "default options");
    auto kept = analyseStoredSession(*store, session, *cli, ScanPoints::Kept);
    ASSERT_TRUE(kept) << kept.error().describe();
    auto dropped = analyseStoredSession(*store, session, *cli, ScanPoints::Dropped);
    ASSERT_TRUE(dropped) << dropped.error().describe();
    const auto whole = analysis::analyseSession(records->records, kept->options);
    ASSERT_TRUE(whole) << whole.error().describe();
    ASSERT_FALSE(whole->scurves.empty());
    ASSERT_TRUE(whole->fieldTable && whole->calibration && whole->drift);
    expectSameAnalysis(*whole, kept->result);
    expectSameAnalysis(*whole, dropped->result, false);
    for (const auto& scan : dropped->result.scurves) EXPECT_TRUE(scan.points.empty()) << scan.name;
    EXPECT_EQ(sessionAnalysisJson(session, *whole), sessionAnalysisJson(session, dropped->result));
    EXPECT_EQ(kept->notes, records->notes);
  }
}

}  // namespace
}  // namespace sb::app
