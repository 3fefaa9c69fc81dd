// readSessionRecords on sessions run into a temporary store: every position labelled with its role
// from the re-expanded stored campaign, every sequence with its tag, procedure type, turntable
// axis and planned count, times from the session's first position, the simulated sensor's known
// offset and photometry, a real sensor's from its data sheet and the measured grey sums; and the fallback for
// a campaign this version no longer reads.

#include "acquisition/session_records.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "acquisition/runner.h"
#include "devices/sim/sensor_model.h"
#include "devices/sim/sensor_photometry.h"
#include "support/fake_instruments.h"
#include "support/runner_fixture.h"

namespace sb::acq {
namespace {

using sb::testing::FakeBench;
using sb::testing::RecordingProgress;

// Two scans (x and y, 6 positions of 0.005 deg: 1.3 px), a 2 x 2 grid and 3 random positions, the
// reference revisited before the first position, after every 4 and at the end.
const char* const kCampaign = R"toml(
[campaign]
name = "records-test"
operator = "test"
[star]
magnitude = 4.0
band_nm = [560, 820]
[settling]
extra_settle_ms = 100
wait_star_stable = true
star_stable_timeout_ms = 5000
discard_early_exposures = true
[sampling]
samples = 4
max_frames_per_position = 100
max_attempts_per_position = 3
[finish]
lamp = "off"
[reference]
outer_deg = 0.0
inner_deg = 0.0
every_positions = 4
samples = 4
[[procedure]]
type = "scurve"
name = "center-x"
axis = "outer"
start_deg = 0.0
step_deg = 0.005
count = 6
hold_deg = 0.0
approach = "positive"
overshoot_deg = 0.01
[[procedure]]
type = "scurve"
name = "center-y"
axis = "inner"
start_deg = 0.0
step_deg = 0.005
count = 6
hold_deg = 0.0
approach = "positive"
overshoot_deg = 0.01
[[procedure]]
type = "grid"
name = "calibration"
outer_min_deg = -1.0
outer_max_deg = 1.0
outer_step_deg = 2.0
inner_min_deg = -1.0
inner_max_deg = 1.0
inner_step_deg = 2.0
[[procedure]]
type = "random_positions"
name = "random-error"
count = 3
seed = 7
outer_min_deg = -1.0
outer_max_deg = 1.0
inner_min_deg = -1.0
inner_max_deg = 1.0
)toml";

class SessionRecordsTest : public ::testing::Test {
 protected:
  SessionRecordsTest() : store_(sb::testing::openStore(dir_.file("store.sqlite"))) {}

  // Runs `campaignText` on the fake bench, storing `storedCampaignText` as the session's campaign.
  db::SessionId run(const std::string& storedCampaignText) {
    plan_ = sb::testing::planFromText(kCampaign, bench_);
    CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake_), store_, progress_, stop_);
    db::SessionInfo info = sb::testing::testSessionInfo();
    info.campaignText = storedCampaignText;
    auto outcome = runner.run(info);
    EXPECT_TRUE(outcome.has_value()) << outcome.error().describe();
    EXPECT_EQ(outcome->status, db::SessionStatus::Completed) << outcome->reason;
    return outcome->session;
  }

  sb::testing::RunnerTempDir dir_;
  db::Store store_;
  BenchConfig bench_ = defaultBenchConfig();
  Plan plan_;
  FakeBench fake_;
  RecordingProgress progress_;
  std::atomic<bool> stop_{false};
};

TEST_F(SessionRecordsTest, LabelsEveryPositionAndSequenceFromTheStoredCampaign) {
  const db::SessionId session = run(kCampaign);
  auto read = readStoredSessionRecords(store_, session, bench_, devices::sim::onAxisPhotometry);
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_TRUE(read->labelledFromCampaign);
  EXPECT_TRUE(read->notes.empty()) << read->notes.front();
  const analysis::SessionRecords& records = read->records;
  EXPECT_EQ(records.session, session);
  EXPECT_TRUE(records.completed);
  ASSERT_EQ(records.sequences.size(), 4u);

  struct Expected {
    const char* name;
    const char* procedure;
    std::string_view analysis;
    std::optional<analysis::ScanAxis> axis;
    std::size_t planned;
  };
  const Expected expected[] = {
      {"center-x", "scurve", analysis::analysis_kind::kSCurve, analysis::ScanAxis::Outer, 6},
      {"center-y", "scurve", analysis::analysis_kind::kSCurve, analysis::ScanAxis::Inner, 6},
      {"calibration", "grid", analysis::analysis_kind::kGrid, std::nullopt, 4},
      {"random-error", "random_positions", analysis::analysis_kind::kRandomError, std::nullopt, 3},
  };
  std::size_t references = 0;
  double previousTimeS = -1.0;
  for (std::size_t s = 0; s < 4; ++s) {
    const analysis::SequenceRecord& sequence = records.sequences[s];
    const PlannedSequence& planned = plan_.sequences[s];
    EXPECT_EQ(sequence.ordinal, static_cast<std::int64_t>(s));
    EXPECT_EQ(sequence.name, expected[s].name);
    EXPECT_EQ(sequence.procedure, expected[s].procedure);
    EXPECT_EQ(sequence.analysis, expected[s].analysis);
    EXPECT_EQ(sequence.scannedAxis, expected[s].axis);
    EXPECT_EQ(sequence.plannedPositions, expected[s].planned);
    EXPECT_EQ(read->sequenceIds.at(sequence.ordinal), (*store_.sequences(session))[s].sequence.id);
    // Every planned position was reached, reference revisits included, in ordinal order.
    ASSERT_EQ(sequence.positions.size(), planned.positions.size());
    for (std::size_t k = 0; k < sequence.positions.size(); ++k) {
      const analysis::PositionRecord& position = sequence.positions[k];
      const PlannedPosition& plannedPosition = planned.positions[k];
      EXPECT_EQ(position.ordinal, plannedPosition.ordinal);
      const bool reference = plannedPosition.role == PositionRole::Reference;
      EXPECT_EQ(position.role,
                reference ? analysis::PositionRole::Reference : analysis::PositionRole::Measurement);
      if (reference) {
        ++references;
        EXPECT_EQ(position.outerDeg, 0.0);
        EXPECT_EQ(position.innerDeg, 0.0);
      }
      EXPECT_EQ(position.outerDeg, plannedPosition.outerDeg);
      EXPECT_EQ(position.innerDeg, plannedPosition.innerDeg);
      EXPECT_EQ(position.stats.count, 4u);
      // Times from the session's first position, ascending through the session.
      EXPECT_GT(position.timeS, previousTimeS);
      previousTimeS = position.timeS;
    }
  }
  EXPECT_EQ(records.sequences[0].positions.front().timeS, 0.0);
  // Before the first position, after every 4 of the 19 measurement positions, and at the end.
  EXPECT_EQ(references, static_cast<std::size_t>(plan_.referenceCount()));
  EXPECT_GE(references, 5u);

  // A simulated sensor: the truth of the offset and the photometry are known.
  EXPECT_EQ(records.knownOffsetXPx, 0.0);
  EXPECT_EQ(records.knownOffsetYPx, 0.0);
  ASSERT_TRUE(records.photometry.has_value());
  EXPECT_EQ(records.photometrySource, "simulated sensor");
  EXPECT_GT(records.photometry->signalElectrons, 0.0);
  EXPECT_EQ(records.photometry->sigmaPx, bench_.sensor.sim.pixel.sigmaPx);
}

TEST_F(SessionRecordsTest, TheSimulatedSensorsPhotometryIsWhatItRendersWith) {
  const auto photometry = simulatedSensorPhotometry(bench_, 4.0, {560, 820}, devices::sim::onAxisPhotometry);
  ASSERT_TRUE(photometry) << photometry.error().describe();
  auto model = devices::sim::SensorModel::create(sensorSimParams(bench_, bench_.seed));
  ASSERT_TRUE(model);
  const double ePerGrey = model->electronsPerDn();
  EXPECT_NEAR(ePerGrey, 50000.0 / 256.0 / 2.47, 1e-9);  // Table 1's chain
  EXPECT_DOUBLE_EQ(photometry->signalElectrons,
                   model->signalElectrons(4.0, 560, 820, bench_.sensor.exposure));
  EXPECT_DOUBLE_EQ(photometry->backgroundElectrons, bench_.sensor.sim.noise.backgroundMeanGrey * ePerGrey);
  EXPECT_DOUBLE_EQ(photometry->readNoiseElectrons, std::hypot(bench_.sensor.sim.noise.backgroundStdGrey,
                                                              bench_.sensor.sim.noise.readNoiseE / ePerGrey) *
                                                       ePerGrey);
  EXPECT_EQ(photometry->area, bench_.sensor.sim.pixel.area);
  EXPECT_EQ(photometry->fillFactor, bench_.sensor.sim.pixel.fillFactor);
  EXPECT_EQ(photometry->windowSidePx, bench_.sensor.sim.onBoard.centroidWindowPx);
  // One magnitude fainter: 10^(-0.4) of the signal.
  const auto fainter = simulatedSensorPhotometry(bench_, 5.0, {560, 820}, devices::sim::onAxisPhotometry);
  ASSERT_TRUE(fainter);
  EXPECT_NEAR(fainter->signalElectrons / photometry->signalElectrons, std::pow(10.0, -0.4), 1e-12);
}

TEST_F(SessionRecordsTest, ACampaignThatNoLongerReadsFallsBackToTheScannedAxisAndSaysSo) {
  // Stored under a procedure type this version does not know.
  std::string stored = kCampaign;
  stored.replace(stored.find("type = \"grid\""), 13, "type = \"grid_v0\"");
  const db::SessionId session = run(stored);
  auto read = readStoredSessionRecords(store_, session, bench_, devices::sim::onAxisPhotometry);
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_FALSE(read->labelledFromCampaign);
  ASSERT_EQ(read->notes.size(), 2u);
  EXPECT_NE(read->notes[0].find("no longer reads with this version"), std::string::npos) << read->notes[0];
  EXPECT_NE(read->notes[0].find("grid_v0"), std::string::npos) << read->notes[0];
  EXPECT_NE(read->notes[1].find("no photometry"), std::string::npos);
  const analysis::SessionRecords& records = read->records;
  ASSERT_EQ(records.sequences.size(), 4u);
  const std::string_view tags[] = {analysis::analysis_kind::kSCurve, analysis::analysis_kind::kSCurve,
                                   analysis::analysis_kind::kRandomError,
                                   analysis::analysis_kind::kRandomError};
  for (std::size_t s = 0; s < 4; ++s) {
    const analysis::SequenceRecord& sequence = records.sequences[s];
    EXPECT_EQ(sequence.analysis, tags[s]) << sequence.name;
    EXPECT_EQ(sequence.procedure, "unknown");
    EXPECT_EQ(sequence.plannedPositions, sequence.positions.size());
    for (const auto& position : sequence.positions)
      EXPECT_EQ(position.role, analysis::PositionRole::Measurement);
  }
  EXPECT_EQ(records.sequences[1].scannedAxis, analysis::ScanAxis::Inner);
  EXPECT_FALSE(records.photometry.has_value());
  EXPECT_EQ(records.knownOffsetXPx, 0.0);  // the bench still says the sensor is simulated
}

TEST_F(SessionRecordsTest, ARealSensorHasNoKnownOffsetAndAnUnknownSessionIsNotFound) {
  const db::SessionId session = run(kCampaign);
  BenchConfig real = bench_;
  real.sensor.link.kind = LinkKind::Tcp;
  auto read = readStoredSessionRecords(store_, session, real, devices::sim::onAxisPhotometry);
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_FALSE(read->records.knownOffsetXPx.has_value());
  EXPECT_FALSE(read->records.knownOffsetYPx.has_value());
  EXPECT_FALSE(read->records.photometry.has_value());
  EXPECT_TRUE(read->labelledFromCampaign);
  auto missing = readSessionRecords(store_, session + 1, bench_, devices::sim::onAxisPhotometry);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::NotFound);
}

// A real sensor's data sheet in the bench, and the fake sensor's grey sums: 5000 grey over 9 pixels
// everywhere but near the centre (the S-curve scans and the reference revisits), where it is 9000.
// The bound must take its signal from the random-error and grid measurement positions alone.
TEST_F(SessionRecordsTest, ARealSensorsBoundComesFromItsDataSheetAndTheMeasuredGreySums) {
  fake_.sensor.mutate = [](devices::StarList& list) {
    for (devices::StarRecord& star : list.stars) {
      const bool nearCentre = std::abs(star.xPx - 511.5) < 0.05 * sb::testing::kPxPerDeg &&
                              std::abs(star.yPx - 511.5) < 0.05 * sb::testing::kPxPerDeg;
      star.greySum = nearCentre ? 9000 : 5000;
      star.pixelCount = 9;
    }
  };
  const db::SessionId session = run(kCampaign);
  BenchConfig real = bench_;
  real.sensor.link.kind = LinkKind::Tcp;
  const SensorDataSheet sheet{2.5, 12.0, 0.6, analysis::SensitiveArea::Right, 0.8, 3.0, 7};
  real.sensor.photometry = sheet;
  auto read = readStoredSessionRecords(store_, session, real, devices::sim::onAxisPhotometry);
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_TRUE(read->notes.empty()) << read->notes.front();
  const analysis::SessionRecords& records = read->records;
  // No random or grid position lies near the centre, where the grey sum is the other one.
  for (const auto& sequence : records.sequences) {
    if (sequence.analysis != analysis::analysis_kind::kRandomError &&
        sequence.analysis != analysis::analysis_kind::kGrid)
      continue;
    for (const auto& position : sequence.positions) {
      if (position.role == analysis::PositionRole::Measurement) {
        EXPECT_GT(std::hypot(position.outerDeg, position.innerDeg), 0.1) << sequence.name;
      }
    }
  }
  ASSERT_TRUE(records.photometry.has_value()) << records.photometryMissing;
  EXPECT_NE(records.photometrySource.find("[sensor.photometry]"), std::string::npos)
      << records.photometrySource;
  EXPECT_TRUE(records.photometryMissing.empty());
  // (5000 - 3 grey x 9 pixels) x 2.5 e-/grey / FF 0.8, on full pixels.
  analysis::PhotometricParams expected;
  expected.signalElectrons = (5000.0 - 3.0 * 9.0) * 2.5 / 0.8;
  expected.sigmaPx = 0.6;
  expected.backgroundElectrons = 3.0 * 2.5;
  expected.readNoiseElectrons = 12.0;
  expected.area = analysis::SensitiveArea::Right;
  expected.fillFactor = 0.8;
  expected.windowSidePx = 7;
  const analysis::PhotometricParams& got = *records.photometry;
  EXPECT_DOUBLE_EQ(got.signalElectrons, expected.signalElectrons);
  EXPECT_EQ(got.sigmaPx, expected.sigmaPx);
  EXPECT_DOUBLE_EQ(got.backgroundElectrons, expected.backgroundElectrons);
  EXPECT_EQ(got.readNoiseElectrons, expected.readNoiseElectrons);
  EXPECT_EQ(got.area, expected.area);
  EXPECT_EQ(got.fillFactor, expected.fillFactor);
  EXPECT_EQ(got.windowSidePx, expected.windowSidePx);
  EXPECT_EQ(got.phaseSteps, expected.phaseSteps);

  // The session analysis puts the library's bound for those parameters beside both sequences.
  const auto bound = analysis::randomErrorBound(expected);
  ASSERT_TRUE(bound) << bound.error().describe();
  const auto analysed = analysis::analyseSession(records);
  ASSERT_TRUE(analysed) << analysed.error().describe();
  ASSERT_EQ(analysed->randomErrors.size(), 2u);
  for (const auto& r : analysed->randomErrors) {
    ASSERT_TRUE(r.bound.has_value()) << r.name;
    EXPECT_NEAR(r.bound->boundXPx, bound->meanXPx, 1e-12 * bound->meanXPx) << r.name;
    EXPECT_NEAR(r.bound->boundYPx, bound->meanYPx, 1e-12 * bound->meanYPx) << r.name;
  }
}

TEST_F(SessionRecordsTest, WithoutADataSheetARealSensorsBoundIsNotComputedAndTheReasonNamesTheKeys) {
  const db::SessionId session = run(kCampaign);
  BenchConfig real = bench_;
  real.sensor.link.kind = LinkKind::Parport;
  auto read = readStoredSessionRecords(store_, session, real, devices::sim::onAxisPhotometry);
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_FALSE(read->records.photometry.has_value());
  for (const char* key : {"[sensor.photometry]", "gain_e_per_grey", "read_noise_e", "sigma_px"})
    EXPECT_NE(read->records.photometryMissing.find(key), std::string::npos) << key;
  ASSERT_EQ(read->notes.size(), 1u);
  EXPECT_NE(read->notes[0].find(read->records.photometryMissing), std::string::npos);
  const auto analysed = analysis::analyseSession(read->records);
  ASSERT_TRUE(analysed) << analysed.error().describe();
  int listed = 0;
  for (const auto& entry : analysed->notComputed) {
    if (entry.what.find("random error bound") == std::string::npos) continue;
    EXPECT_EQ(entry.why, "no photometry: " + read->records.photometryMissing) << entry.what;
    ++listed;
  }
  EXPECT_EQ(listed, 2);  // the grid and the random positions
}

TEST(DataSheetPhotometry, ABackgroundAboveTheGreySumIsNoSignalAndSaysSo) {
  const SensorDataSheet sheet{2.0, 5.0, 0.5, analysis::SensitiveArea::Full, 1.0, 40.0, 5};
  const auto none = dataSheetPhotometry(sheet, -50.0);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::InvalidArgument);
  EXPECT_NE(none.error().message.find("background_mean_grey 40"), std::string::npos) << none.error().message;
  const auto some = dataSheetPhotometry(sheet, 1000.0);
  ASSERT_TRUE(some) << some.error().describe();
  EXPECT_EQ(some->signalElectrons, 2000.0);
  EXPECT_EQ(some->backgroundElectrons, 80.0);
}

}  // namespace
}  // namespace sb::acq
