// End-to-end tests of the session analysis through the program: a small campaign with every
// procedure of the paper (centre scans along x and y, field scans, random positions, a grid, a
// reference revisit) on the embedded simulated bench, then `analyse --json`, the stored run,
// `model export` and `analyse --model` (with a model made for another sensor refused); the same
// session said to come from a real sensor, with and without its data sheet (the Cramér-Rao bound).

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "acquisition/bench_config.h"
#include "acquisition/bench_config_text.h"
#include "acquisition/session_records.h"
#include "analysis/random_error_bound.h"
#include "bench/program_test_support.h"
#include "db/model_file.h"
#include "db/store.h"
#include "devices/sim/sensor_photometry.h"

namespace sb::testing {
namespace {

// The paper's procedures, small: scans of 60 positions (1.2 px), 5 samples per position, a 5 x 5
// grid over the paper's 16 deg, 10 random positions; the centre is revisited every 60 positions.
constexpr const char* kSmallPaper = R"toml(
[campaign]
name = "small-paper"
operator = "test"

[star]
magnitude = 4.0
band_nm = [560, 820]

[sampling]
samples = 5

[reference]
outer_deg = 0.0
inner_deg = 0.0
every_positions = 60
samples = 5

[[procedure]]
type = "random_positions"
name = "random-error"
count = 10
seed = 7
outer_min_deg = -8.0
outer_max_deg = 8.0
inner_min_deg = -8.0
inner_max_deg = 8.0

[[procedure]]
type = "scurve"
name = "center-x"
axis = "outer"
start_deg = 0.0
step_deg = 0.0004
count = 60

[[procedure]]
type = "scurve"
name = "center-y"
axis = "inner"
start_deg = 0.0
step_deg = 0.0004
count = 60

[[procedure]]
type = "scurve_field"
name = "field-x"
axis = "outer"
field_outer_deg = [4.0, 8.0]
field_inner_deg = 0.0
start_deg = 0.0
step_deg = 0.0004
count = 60

[[procedure]]
type = "grid"
name = "calibration"
outer_min_deg = -8.0
outer_max_deg = 8.0
outer_step_deg = 4.0
inner_min_deg = -8.0
inner_max_deg = 8.0
inner_step_deg = 4.0
)toml";

nlohmann::json lastJsonEvent(const ProgramResult& r, const std::string& event) {
  nlohmann::json found;
  for (const auto& line : r.outLines()) {
    if (line.empty() || line.front() != '{') continue;
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded() && j.value("event", std::string{}) == event) found = j;
  }
  return found;
}

class AnalysisProgramTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new Workdir();
    dir_->write("small-paper.toml", kSmallPaper);
    run_ = new ProgramResult(runProgram(*dir_, {"run", "small-paper.toml", "--json"}));
  }
  static void TearDownTestSuite() {
    delete run_;
    delete dir_;
  }
  static Workdir* dir_;
  static ProgramResult* run_;
};
Workdir* AnalysisProgramTest::dir_ = nullptr;
ProgramResult* AnalysisProgramTest::run_ = nullptr;

TEST_F(AnalysisProgramTest, RunClosesWithOneAnalysisObjectOfTheWholeSession) {
  ASSERT_EQ(run_->exitCode, 0) << run_->err;
  // With --json every line is JSON, the closing one included.
  EXPECT_EQ(run_->lastOutLine(), R"({"event":"session","session":1})");
  for (const auto& line : run_->outLines()) EXPECT_TRUE(nlohmann::json::accept(line)) << line;
  const auto a = lastJsonEvent(*run_, "analysis");
  ASSERT_FALSE(a.is_null()) << run_->out;
  EXPECT_EQ(a["schema"], 1);
  EXPECT_EQ(a["session"], 1);

  ASSERT_EQ(a["sequences"].size(), 4u) << a.dump(1);  // center-x, center-y, field-x-1, field-x-2
  for (const auto& s : a["sequences"]) {
    EXPECT_EQ(s["positions"], 60) << s.dump();
    EXPECT_GE(s["amplitude_px"].get<double>(), 0.005) << s.dump();
    EXPECT_LT(s["amplitude_px"].get<double>(), 0.2) << s.dump();
    EXPECT_GT(s["phase_rad"].get<double>(), -3.1416);
    EXPECT_LE(s["phase_rad"].get<double>(), 3.1416);
    // The simulated sensor's offset is known: the eq. 16 phase is given.
    EXPECT_TRUE(s.contains("phase_eq16_rad")) << s.dump();
    EXPECT_TRUE(s.contains("improvement_pct")) << s.dump();
    // The simulated sensor's sensitive area makes the S-curve along x (its y one is small):
    // compensation improves every x scan.
    if (s["axis"] == "x") {
      EXPECT_GT(s["improvement_pct"].get<double>(), 10.0) << s.dump();
    }
    ASSERT_EQ(s["harmonics"].size(), 1u);
    EXPECT_EQ(s["harmonics"][0]["k"], 1);
    EXPECT_TRUE(s.contains("out_of_sample")) << s.dump();
  }
  EXPECT_EQ(a["sequences"][0]["name"], "center-x");
  EXPECT_EQ(a["sequences"][0]["axis"], "x");
  EXPECT_EQ(a["sequences"][0]["scanned_axis"], "outer");
  EXPECT_EQ(a["sequences"][1]["axis"], "y");

  // Table 2: the centre scan first, then the field scans along x, each with the centre model.
  ASSERT_TRUE(a.contains("field_table")) << a.dump(1);
  const auto& table = a["field_table"];
  ASSERT_GE(table.size(), 3u);
  EXPECT_EQ(table[0]["name"], "center-x");
  EXPECT_TRUE(table[0]["centre"].get<bool>());
  for (const auto& row : table) {
    EXPECT_TRUE(row.contains("std_after_centre_model_px")) << row.dump();
    EXPECT_TRUE(row.contains("std_after_own_model_px")) << row.dump();
  }
  // x rows first (centre, 4, 8 deg), then y's centre.
  ASSERT_EQ(table.size(), 4u);
  EXPECT_NEAR(table[1]["outer_deg"].get<double>(), 4.0, 1e-9);
  EXPECT_NEAR(table[2]["outer_deg"].get<double>(), 8.0, 1e-9);
  EXPECT_EQ(table[3]["name"], "center-y");

  ASSERT_TRUE(a.contains("random_error"));
  ASSERT_EQ(a["random_error"].size(), 2u);  // the random positions and the grid
  EXPECT_EQ(a["random_error"][0]["positions"], 10);
  EXPECT_GT(a["random_error"][0]["x_px"].get<double>(), 0.0);
  // The simulated sensor's photometry gives the Cramer-Rao bound.
  EXPECT_GT(a["random_error"][0]["crlb_x_px"].get<double>(), 0.0) << a["random_error"].dump();

  ASSERT_TRUE(a.contains("calibration")) << a["not_computed"].dump(1);
  const auto& cal = a["calibration"];
  EXPECT_EQ(cal["positions"], 25);
  EXPECT_GT(cal["focal_length_px"].get<double>(), 2000.0);
  EXPECT_GT(cal["accuracy_arcsec"]["before"]["total"].get<double>(), 0.0);
  EXPECT_TRUE(cal["accuracy_arcsec"].contains("after")) << a["not_computed"].dump(1);

  ASSERT_TRUE(a.contains("drift"));
  EXPECT_GE(a["drift"]["revisits"].get<int>(), 2);
  EXPECT_TRUE(a["not_computed"].is_array());
}

TEST_F(AnalysisProgramTest, TheRunIsStoredWithItsOptionsVersionAndEveryPosition) {
  ASSERT_EQ(run_->exitCode, 0) << run_->err;
  auto store = db::Store::openReadOnly(dir_->file("starbench.sqlite"));
  ASSERT_TRUE(store.has_value()) << store.error().message;
  auto runs = store->analysisRuns(1);
  ASSERT_TRUE(runs.has_value()) << runs.error().message;
  ASSERT_EQ(runs->size(), 1u);
  const auto& stored = runs->front();
  EXPECT_EQ(stored.resultSchema, 1);
  EXPECT_NE(stored.softwareVersion.find("starbench"), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(stored.optionsJson)["method"], "optics");
  EXPECT_EQ(nlohmann::json::parse(stored.resultJson)["sequences"].size(), 4u);
  auto points = store->analysisRunPoints(stored.id);
  ASSERT_TRUE(points.has_value()) << points.error().message;
  EXPECT_EQ(points->scurve.size(), 4u * 60u);
  EXPECT_EQ(points->grid.size(), 25u);
  for (const auto& p : points->scurve) {
    EXPECT_GE(p.trueSubPixel, 0.0);
    EXPECT_LT(p.trueSubPixel, 1.0);
    EXPECT_NEAR(p.errorPx, p.measuredPx - p.truePx, 1e-9);
  }

  // `analyse` on the stored session prints the same object.
  auto again = runProgram(*dir_, {"analyse", "1", "--json"});
  ASSERT_EQ(again.exitCode, 0) << again.err;
  auto replayed = nlohmann::json::parse(again.outLines().front());
  auto live = lastJsonEvent(*run_, "analysis");
  live.erase("event");
  EXPECT_FALSE(replayed.contains("event"));
  EXPECT_EQ(replayed, live);
}

TEST_F(AnalysisProgramTest, ModelExportThenAnalyseWithTheModel) {
  ASSERT_EQ(run_->exitCode, 0) << run_->err;
  auto exported = runProgram(*dir_, {"model", "export", "1", "--out", "model.json"});
  ASSERT_EQ(exported.exitCode, 0) << exported.err;
  auto model = db::readModelFile(dir_->file("model.json"));
  ASSERT_TRUE(model.has_value()) << model.error().message;
  EXPECT_EQ(model->x.sourceSequence, "center-x");
  EXPECT_EQ(model->y.sourceSequence, "center-y");
  EXPECT_EQ(model->source.session, 1);
  EXPECT_FALSE(model->validFor.sensorSerial.empty());
  ASSERT_TRUE(model->calibration.has_value());
  EXPECT_EQ(model->calibration->sourceSequence, "calibration");

  auto withModel = runProgram(*dir_, {"analyse", "1", "--json", "--model", "model.json"});
  ASSERT_EQ(withModel.exitCode, 0) << withModel.err;
  auto a = nlohmann::json::parse(withModel.outLines().front());
  for (const auto& s : a["sequences"]) EXPECT_TRUE(s.contains("std_after_given_model_px")) << s.dump();
  // The model is the session's own: compensating its centre scan with it gives the same std.
  EXPECT_NEAR(a["sequences"][0]["std_after_given_model_px"].get<double>(),
              a["sequences"][0]["std_after_px"].get<double>(), 1e-9);
  EXPECT_EQ(a["calibration"]["model_source"], "--model");

  // A model made for another sensor is refused, naming both, unless --force.
  std::string text = readFile(dir_->file("model.json"));
  const std::string serial = "\"" + model->validFor.sensorSerial + "\"";
  text.replace(text.find(serial), serial.size(), "\"OTHER-42\"");
  dir_->write("other.json", text);
  auto refused = runProgram(*dir_, {"analyse", "1", "--model", "other.json"});
  EXPECT_EQ(refused.exitCode, 2) << refused.err;
  EXPECT_NE(refused.err.find("OTHER-42"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("--force"), std::string::npos) << refused.err;
  EXPECT_TRUE(refused.out.empty()) << refused.out;
  auto forced = runProgram(*dir_, {"analyse", "1", "--model", "other.json", "--force"});
  EXPECT_EQ(forced.exitCode, 0) << forced.err;

  auto missing = runProgram(*dir_, {"analyse", "1", "--model", "nope.json"});
  EXPECT_EQ(missing.exitCode, 2) << missing.err;
  EXPECT_NE(missing.err.find("nope.json"), std::string::npos) << missing.err;

  auto noScan = runProgram(*dir_, {"model", "export", "1", "--sequence", "nope", "--out", "x.json"});
  EXPECT_EQ(noScan.exitCode, 2) << noScan.err;
  EXPECT_NE(noScan.err.find("'nope'"), std::string::npos) << noScan.err;
  EXPECT_FALSE(std::filesystem::exists(dir_->file("x.json")));
}

TEST_F(AnalysisProgramTest, TextReportHasThePapersLayout) {
  ASSERT_EQ(run_->exitCode, 0) << run_->err;
  auto text = runProgram(*dir_, {"analyse", "1"});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("Table 2"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("Section 5: calibration"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("single-star accuracy"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("paper"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("Drift of the reference position"), std::string::npos) << text.out;
}

// The suite's session in a store of its own, its stored bench rewritten: the same samples, now
// said to come from a real sensor (with or without a data sheet).
void copyStoreWithBench(const Workdir& from, const Workdir& to, const acq::BenchConfig& bench) {
  for (const char* suffix : {"", "-wal", "-shm"}) {
    const auto source = from.file(std::string("starbench.sqlite") + suffix);
    if (std::filesystem::exists(source))
      std::filesystem::copy_file(source, to.file(std::string("starbench.sqlite") + suffix));
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(to.file("starbench.sqlite").c_str(), &db), SQLITE_OK);
  sqlite3_stmt* update = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "UPDATE sessions SET bench_text = ?1 WHERE id = 1", -1, &update, nullptr),
            SQLITE_OK);
  const std::string text = acq::benchConfigToToml(bench);
  sqlite3_bind_text(update, 1, text.c_str(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
  EXPECT_EQ(sqlite3_step(update), SQLITE_DONE);
  sqlite3_finalize(update);
  sqlite3_close(db);
}

acq::BenchConfig realSensorBench(const Workdir& dir) {
  auto store = db::Store::openReadOnly(dir.file("starbench.sqlite"));
  EXPECT_TRUE(store);
  auto bench = acq::parseBenchConfig(store->session(1)->info.benchText, "stored");
  EXPECT_TRUE(bench) << bench.error().message;
  bench->sensor.link.kind = acq::LinkKind::Tcp;
  bench->sensor.link.tcp.host = "sensor-bridge";
  bench->clock = acq::ClockKind::Steady;
  return *bench;
}

TEST_F(AnalysisProgramTest, ARealSensorsDataSheetGivesTheBoundFromTheMeasuredGreySums) {
  ASSERT_EQ(run_->exitCode, 0) << run_->err;
  Workdir dir;
  acq::BenchConfig bench = realSensorBench(*dir_);
  // The simulated lab sensor's own figures, as a data sheet would give them.
  bench.sensor.photometry =
      acq::SensorDataSheet{50000.0 / 256.0 / 2.47, 15.8, 0.32, analysis::SensitiveArea::LShape, 0.8, 0.02, 5};
  copyStoreWithBench(*dir_, dir, bench);

  auto r = runProgram(dir, {"analyse", "1", "--json", "--store"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto a = nlohmann::json::parse(r.outLines().front());
  // The library's bound for the data sheet and the session's mean measured grey sum.
  auto store = db::Store::openReadOnly(dir.file("starbench.sqlite"));
  ASSERT_TRUE(store);
  const auto records = acq::readSessionRecords(*store, 1, bench, devices::sim::onAxisPhotometry);
  ASSERT_TRUE(records) << records.error().message;
  ASSERT_TRUE(records->photometry);
  EXPECT_GT(records->photometry->signalElectrons, 1000.0);
  const auto bound = analysis::randomErrorBound(*records->photometry);
  ASSERT_TRUE(bound);
  ASSERT_EQ(a["random_error"].size(), 2u) << a.dump(1);
  for (const auto& e : a["random_error"]) {
    ASSERT_TRUE(e.contains("crlb_x_px")) << a["not_computed"].dump(1);
    EXPECT_DOUBLE_EQ(e["crlb_x_px"].get<double>(), bound->meanXPx);
    EXPECT_DOUBLE_EQ(e["crlb_y_px"].get<double>(), bound->meanYPx);
  }
  for (const auto& entry : a["not_computed"])
    EXPECT_EQ(entry["what"].get<std::string>().find("random error bound"), std::string::npos) << entry.dump();
  // Stored with the run.
  auto runs = store->analysisRuns(1);
  ASSERT_TRUE(runs);
  ASSERT_FALSE(runs->empty());
  EXPECT_EQ(nlohmann::json::parse(runs->back().resultJson)["random_error"], a["random_error"]);
  // And printed in the text report.
  r = runProgram(dir, {"analyse", "1"});
  EXPECT_NE(r.out.find("Cramer-Rao bound x"), std::string::npos) << r.out;
}

TEST_F(AnalysisProgramTest, ARealSensorWithoutADataSheetListsTheBoundAndTheKeysThatWouldGiveIt) {
  ASSERT_EQ(run_->exitCode, 0) << run_->err;
  Workdir dir;
  copyStoreWithBench(*dir_, dir, realSensorBench(*dir_));
  auto r = runProgram(dir, {"analyse", "1", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto a = nlohmann::json::parse(r.outLines().front());
  int listed = 0;
  for (const auto& e : a["random_error"]) EXPECT_FALSE(e.contains("crlb_x_px")) << e.dump();
  for (const auto& entry : a["not_computed"]) {
    if (entry["what"].get<std::string>().find("random error bound") == std::string::npos) continue;
    const auto why = entry["why"].get<std::string>();
    EXPECT_NE(why.find("[sensor.photometry]"), std::string::npos) << why;
    EXPECT_NE(why.find("gain_e_per_grey"), std::string::npos) << why;
    ++listed;
  }
  EXPECT_EQ(listed, 2);
  EXPECT_NE(r.err.find("no photometry for the Cramér-Rao bound"), std::string::npos) << r.err;
}

TEST(AnalysisProgram, Scurve2dCampaignReportsTheXScurveAgainstTheYSubPixelPhase) {
  Workdir dir;
  dir.write("cross.toml", R"toml(
[campaign]
name = "cross"
[sampling]
samples = 5
[[procedure]]
type = "scurve_2d"
name = "xy"
axis = "outer"
start_deg = 0.0
step_deg = 0.0004
count = 60
cross_start_deg = 0.0
cross_step_deg = 0.005
cross_count = 3
)toml");
  auto run = runProgram(dir, {"run", "cross.toml", "--quiet"});
  ASSERT_EQ(run.exitCode, 0) << run.err;
  EXPECT_NE(run.out.find("against the other axis' sub-pixel phase ('xy')"), std::string::npos) << run.out;
  auto json = runProgram(dir, {"analyse", "1", "--json"});
  ASSERT_EQ(json.exitCode, 0) << json.err;
  const auto a = nlohmann::json::parse(json.outLines().front());
  ASSERT_EQ(a["scurve_2d"].size(), 1u) << a.dump(1);
  const auto& g = a["scurve_2d"][0];
  EXPECT_EQ(g["name"], "xy");
  EXPECT_EQ(g["axis"], "x");
  ASSERT_EQ(g["rows"].size(), 3u);
  EXPECT_EQ(g["rows"][2]["name"], "xy@cross2");
  EXPECT_NEAR(g["rows"][2]["cross_deg"].get<double>(), 0.01, 1e-12);
  EXPECT_EQ(a["sequences"].size(), 3u);
  EXPECT_FALSE(a.contains("field_table"));
}

}  // namespace
}  // namespace sb::testing
