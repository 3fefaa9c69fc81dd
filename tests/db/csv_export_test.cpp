#include "db/csv_export.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <sstream>

#include "db/session_writer.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::exampleSession;
using testing::patternBatch;
using testing::TempDir;

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A small RFC 4180 reader, to check the files parse back to the values written.
std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false;
  bool fieldStarted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"' && !fieldStarted) {
      quoted = true;
      fieldStarted = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
      fieldStarted = false;
    } else if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') {
      rows.back().push_back(field);
      field.clear();
      fieldStarted = false;
      rows.emplace_back();
      ++i;
    } else {
      field += c;
      fieldStarted = true;
    }
  }
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

TEST(CsvExport, WritesOneFilePerTableWithOnlyThatSession) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  auto store = Store::open(path);
  ASSERT_TRUE(store);
  const SessionId first = *store->createSession(exampleSession());
  const SessionId second = *store->createSession(exampleSession());
  const SequenceId sequenceA = *store->addSequence({first, 0, "scurve_outer", "outer", R"({"a":"x,y"})"});
  const SequenceId sequenceB = *store->addSequence({second, 0, "scurve_inner", "inner", "{}"});
  {
    auto writer = SessionWriter::open(path, first);
    PositionBatch batch = patternBatch(sequenceA, 0, 3);
    batch.windows.push_back(WindowRecord{1, 0, 10, 20, 2, 1, {7, 513}});
    batch.events.push_back(EventRecord{5, Severity::Warning, "crc_error", "sensor",
                                       "CRC \"mismatch\", resynced", EventAction::Ignored});
    ASSERT_TRUE((*writer)->writePosition(batch));
    ASSERT_TRUE((*writer)->writePosition(patternBatch(sequenceA, 1, 3)));
    ASSERT_TRUE((*writer)->close());
    auto other = SessionWriter::open(path, second);
    ASSERT_TRUE((*other)->writePosition(patternBatch(sequenceB, 0, 4)));
    ASSERT_TRUE((*other)->close());
  }
  ASSERT_TRUE(store->addAnalysisResult(first, sequenceA, "sine_fit", R"({"amplitude_px":0.062})"));
  const ScurvePointRow point{sequenceA, 1, 0.0004, 511.52, 0.52, 511.53, 0.01, 0.0098, 2e-4, std::nullopt};
  ASSERT_TRUE(store->addAnalysisRun(first, AnalysisRunRecord{0, 0, "", "test", "{}", "{}", 1, ""},
                                    std::span(&point, 1), {}));
  ASSERT_TRUE(store->addAnalysisRun(second, AnalysisRunRecord{0, 0, "", "test", "{}", "{}", 1, ""}, {}, {}));

  const auto out = dir.file("export/session1");
  auto files = exportCsv(*store, first, out);
  ASSERT_TRUE(files) << files.error().describe();
  EXPECT_EQ(files->size(), 13u);

  const auto sessions = parseCsv(readFile(out / "sessions.csv"));
  ASSERT_EQ(sessions.size(), 2u);
  EXPECT_EQ(sessions[0][0], "id");
  EXPECT_EQ(sessions[1][0], "1");
  const auto notesColumn = std::find(sessions[0].begin(), sessions[0].end(), "notes") - sessions[0].begin();
  EXPECT_EQ(sessions[1][notesColumn], exampleSession().notes);  // commas, quotes and a line break round-trip

  const auto samples = parseCsv(readFile(out / "samples.csv"));
  ASSERT_EQ(samples.size(), 1u + 6u);  // header + 2 positions x 3 samples of session 1 only
  EXPECT_EQ(samples[0][0], "position_id");
  EXPECT_EQ(samples[0][8], "x_px");
  EXPECT_EQ(std::stod(samples[1][8]), testing::patternX(0, 0));  // shortest round-trip form

  const auto windows = parseCsv(readFile(out / "raw_windows.csv"));
  ASSERT_EQ(windows.size(), 2u);
  EXPECT_EQ(windows[1].back(), "7 513");

  const auto events = parseCsv(readFile(out / "events.csv"));
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[1][7], "CRC \"mismatch\", resynced");
  EXPECT_EQ(events[1][8], "ignored");

  const auto sequences = parseCsv(readFile(out / "sequences.csv"));
  ASSERT_EQ(sequences.size(), 2u);
  EXPECT_EQ(sequences[1][5], R"({"a":"x,y"})");

  EXPECT_EQ(parseCsv(readFile(out / "positions.csv")).size(), 3u);
  EXPECT_EQ(parseCsv(readFile(out / "analysis_results.csv")).size(), 2u);
  EXPECT_EQ(parseCsv(readFile(out / "health_frames.csv")).size(), 1u);  // header only
  EXPECT_EQ(parseCsv(readFile(out / "analysis_runs.csv")).size(), 2u);
  const auto points = parseCsv(readFile(out / "analysis_scurve_points.csv"));
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0][4], "true_px");
  EXPECT_EQ(std::stod(points[1][4]), 511.52);
  EXPECT_EQ(points[1][10], "");  // NULL: no given model
  EXPECT_EQ(parseCsv(readFile(out / "analysis_grid_points.csv")).size(), 1u);
  EXPECT_NE(readFile(out / "positions.csv").find("\r\n"), std::string::npos);
}

TEST(CsvExport, RefusesUnknownSessionAndUnwritableDirectory) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  auto missing = exportCsv(*store, 3, dir.file("out"));
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::NotFound);
  const SessionId id = *store->createSession(exampleSession());
  { std::ofstream(dir.file("plainfile")) << "x"; }
  auto blocked = exportCsv(*store, id, dir.file("plainfile") / "sub");
  ASSERT_FALSE(blocked);
  EXPECT_EQ(blocked.error().code, Errc::Io);
  EXPECT_NE(blocked.error().message.find("plainfile"), std::string::npos);
}

TEST(CsvExport, RefusesANonEmptyDirectoryUnlessOverwriting) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  const SessionId id = *store->createSession(exampleSession());
  const auto out = dir.file("out");
  std::filesystem::create_directories(out);
  { std::ofstream(out / "notes.txt") << "mine"; }
  auto refused = exportCsv(*store, id, out);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::InvalidArgument);
  EXPECT_NE(refused.error().message.find("is not empty"), std::string::npos) << refused.error().message;
  EXPECT_NE(refused.error().message.find("--force"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(out / "sessions.csv"));

  CsvExportOptions overwrite;
  overwrite.overwrite = true;
  ASSERT_TRUE(exportCsv(*store, id, out, overwrite));
  { std::ofstream(out / "sessions.csv", std::ios::app) << "stale tail that must go"; }
  ASSERT_TRUE(exportCsv(*store, id, out, overwrite));  // replaces the earlier export
  EXPECT_EQ(readFile(out / "sessions.csv").find("stale tail"), std::string::npos);
  EXPECT_EQ(readFile(out / "notes.txt"), "mine");
}

TEST(CsvExport, NeverWritesThroughASymbolicLink) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  const SessionId id = *store->createSession(exampleSession());
  const auto target = dir.file("precious.txt");
  { std::ofstream(target) << "precious"; }
  const auto out = dir.file("out");
  std::filesystem::create_directories(out);
  std::filesystem::create_symlink(target, out / "sessions.csv");
  for (const bool overwrite : {false, true}) {
    CsvExportOptions options;
    options.overwrite = overwrite;
    auto result = exportCsv(*store, id, out, options);
    ASSERT_FALSE(result) << "overwrite " << overwrite;
    if (overwrite) {
      EXPECT_EQ(result.error().code, Errc::Permission);
      EXPECT_NE(result.error().message.find("sessions.csv is a symbolic link"), std::string::npos)
          << result.error().message;
    }
    EXPECT_EQ(readFile(target), "precious");
  }
}

}  // namespace
}  // namespace sb::db
