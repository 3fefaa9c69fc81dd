// `report` and `serve` on `--db postgresql://...`: a session pushed to the archive gives the
// report the file gives (the same page but for the line naming where and when it was made and
// the provenance row naming the source; the same figures, drawn from the points the archive's
// data give), and `serve` on the URL answers the sessions list and the session's report page.

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "archive_test_support.h"
#include "bench/program_test_support.h"
#include "bench/serve_test_support.h"

namespace sb::testing {
namespace {

namespace fs = std::filesystem;
using sb::testing::ArchiveDatabase;

// Random error, an S-curve with a stored analysis run and a 3 x 3 grid: the report's tables and
// figures of each kind, in well under a second of simulated bench.
std::string campaignText() {
  return archiveCampaign("archived-report", 4, R"toml(
[[procedure]]
type = "random_positions"
name = "random-error"
count = 4
seed = 5
outer_min_deg = -6.0
outer_max_deg = 6.0
inner_min_deg = -6.0
inner_max_deg = 6.0
)toml" + centerXScurve(0.0004, 55) + calibrationGrid3x3());
}

// The page without what names its source and its making: the "made ... from the store" line and
// the provenance table's "store" row.
std::string withoutSource(std::string html) {
  for (const std::string start : {"<p class=\"muted\">Sensor ", "<tr><th>store</th>"}) {
    const auto at = html.find(start);
    if (at == std::string::npos) return "missing " + start + " in " + html;
    const std::string end = start[1] == 'p' ? "</p>" : "</tr>";
    html.erase(at, html.find(end, at) + end.size() - at);
  }
  return html;
}

// Two events as a fault would leave them, one naming a position and one not: the embedded bench's
// clean run has none, and the archive's reader must hand events back as the file's does.
void plantEvents(const fs::path& store) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(store.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  const int rc = sqlite3_exec(
      db,
      "INSERT INTO events (session_id, position_id, host_time_ns, severity, kind, device, message, action) "
      "SELECT 1, min(id), 2000000000, 'warning', 'timeout', 'sensor', 'no frame within 500 ms', 'retried' "
      "FROM positions; "
      "INSERT INTO events (session_id, position_id, host_time_ns, severity, kind, device, message, action) "
      "VALUES (1, NULL, 1000000000, 'info', 'note', 'runner', 'operator <note> & check', 'none');",
      nullptr, nullptr, &message);
  EXPECT_EQ(rc, SQLITE_OK) << (message ? message : "");
  sqlite3_free(message);
  sqlite3_close(db);
}

class ArchiveReportServe : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_.write("campaign.toml", campaignText());
    auto run = runProgram(dir_, {"run", "campaign.toml", "--quiet"});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    ASSERT_EQ(run.lastOutLine(), "session 1");
    plantEvents(dir_.file("starbench.sqlite"));
    auto init = runProgram(dir_, {"archive", "init", "--to", db_.url()});
    ASSERT_EQ(init.exitCode, 0) << init.err;
    auto push = runProgram(dir_, {"archive", "push", "--all", "--to", db_.url()});
    ASSERT_EQ(push.exitCode, 0) << push.err;
  }
  ArchiveDatabase db_;
  Workdir dir_;
};

TEST_F(ArchiveReportServe, TheReportFromTheArchiveIsTheReportFromTheFile) {
  auto fromFile = runProgram(dir_, {"report", "1", "--out", "file"});
  ASSERT_EQ(fromFile.exitCode, 0) << fromFile.err;
  auto fromArchive = runProgram(dir_, {"report", "1", "--out", "archive", "--db", db_.url()});
  ASSERT_EQ(fromArchive.exitCode, 0) << fromArchive.err;

  const std::string file = readFile(dir_.file("file") / "index.html");
  const std::string archived = readFile(dir_.file("archive") / "index.html");
  for (const char* section : {"id=\"random\"", "id=\"scurves\"", "id=\"calibration\"", "id=\"events\""})
    EXPECT_NE(file.find(section), std::string::npos) << section;
  EXPECT_NE(file.find("Events (2)"), std::string::npos);
  EXPECT_NE(file.find("operator &lt;note&gt; &amp; check"), std::string::npos);
  EXPECT_EQ(withoutSource(archived), withoutSource(file));
  EXPECT_NE(archived.find("postgresql://"), std::string::npos) << "the source named";
  EXPECT_EQ(archived.find("does not offer"), std::string::npos) << "nothing left out";

  // The same figures: the points drawn from the archive are the stored ones to the last digit.
  std::size_t figures = 0;
  for (const auto& entry : fs::directory_iterator(dir_.file("file"))) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".png") continue;
    ++figures;
    EXPECT_EQ(readFile(dir_.file("archive") / name), readFile(entry.path())) << name;
  }
  EXPECT_GE(figures, 5u);
}

TEST_F(ArchiveReportServe, ServeOnTheUrlAnswersTheSessionsAndTheReportPage) {
  ServeProgram serve = startServe(dir_, db_.url());
  ASSERT_NE(serve.port, 0) << serve.program->stdoutSoFar();
  EXPECT_NE(serve.program->stdoutSoFar().find("(archive postgresql://"), std::string::npos)
      << serve.program->stdoutSoFar();

  const HttpReply list = httpRequest(serve.port, "GET", "/api/sessions");
  ASSERT_EQ(list.status, 200) << list.body;
  const auto sessions = nlohmann::json::parse(list.body);
  ASSERT_EQ(sessions["sessions"].size(), 1u) << list.body;
  EXPECT_EQ(sessions["sessions"][0]["status"], "completed");
  EXPECT_EQ(sessions["sessions"][0]["live"], false);
  EXPECT_EQ(sessions["sessions"][0]["positions_complete"], 4 + 55 + 9);

  const HttpReply one = httpRequest(serve.port, "GET", "/api/sessions/1");
  ASSERT_EQ(one.status, 200) << one.body;
  EXPECT_EQ(nlohmann::json::parse(one.body)["analysis_runs"].size(), 1u);

  const HttpReply page = httpRequest(serve.port, "GET", "/sessions/1");
  ASSERT_EQ(page.status, 200) << page.body;
  EXPECT_NE(page.body.find("<div class=\"report\">"), std::string::npos);
  EXPECT_NE(page.body.find("id=\"calibration\""), std::string::npos);
  const auto img = page.body.find("<img src=\"/sessions/1/report/");
  ASSERT_NE(img, std::string::npos);
  const auto src = page.body.substr(img + 10, page.body.find('"', img + 10) - img - 10);
  const HttpReply figure = httpRequest(serve.port, "GET", src);
  EXPECT_EQ(figure.status, 200) << src;
  EXPECT_EQ(figure.header("Content-Type"), "image/png");
  EXPECT_EQ(figure.body.compare(0, 4, "\x89PNG"), 0);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/sessions/1/report/index.html").status, 200);

  const HttpReply events = httpRequest(serve.port, "GET", "/api/sessions/1/events");
  ASSERT_EQ(events.status, 200) << events.body;
  const auto listed = nlohmann::json::parse(events.body)["events"];
  ASSERT_EQ(listed.size(), 2u) << events.body;
  EXPECT_EQ(listed[0]["kind"], "note");  // by host time, as the file orders them
  EXPECT_TRUE(listed[0]["position_id"].is_null());
  EXPECT_EQ(listed[1]["kind"], "timeout");
  EXPECT_EQ(listed[1]["position_id"], 1);  // the file's position id, as the archive's export names it

  // The archive holds no session being written: the live routes say so; bad ids and paths as ever.
  const HttpReply progress = httpRequest(serve.port, "GET", "/api/sessions/1/progress");
  EXPECT_EQ(progress.status, 404);
  EXPECT_NE(progress.body.find("finished copies"), std::string::npos) << progress.body;
  EXPECT_EQ(httpRequest(serve.port, "GET", "/sessions/9").status, 404);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/api/sessions/9").status, 404);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/api/sessions/x").status, 400);
  serve.program->signal(SIGTERM);
  EXPECT_EQ(serve.program->wait().exitCode, 0);
}

}  // namespace
}  // namespace sb::testing
