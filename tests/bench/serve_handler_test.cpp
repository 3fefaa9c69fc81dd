// The web server's request handler called directly (no socket): every route on a store built from
// a known pattern, bad ids, bad paths and parameters, methods, the Host check, and a session
// written by a SessionWriter while the handler reads it.

#include "serve_handler.h"

#include <gtest/gtest.h>

#include <atomic>
#include <nlohmann/json.hpp>
#include <thread>

#include "db/db_test_support.h"
#include "db/session_writer.h"
#include "db/store.h"
#include "serve_http.h"

namespace sb::app::serve {
namespace {

using db::testing::patternBatch;
using nlohmann::json;

constexpr int kPositions = 12;
constexpr int kSamples = 5;

class ServeHandlerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = db::Store::open(path());
    ASSERT_TRUE(store) << store.error().message;
    auto session = store->createSession(db::testing::exampleSession());
    ASSERT_TRUE(session) << session.error().message;
    session_ = *session;
    auto sequence = store->addSequence({session_, 0, "scurve_outer", "outer", R"({"count": 12})"});
    ASSERT_TRUE(sequence) << sequence.error().message;
    sequence_ = *sequence;
  }

  std::filesystem::path path() const { return dir_.file("store.sqlite"); }

  // Positions [from, to) of the pattern, with one warning event and the link counters on the last.
  void writePositions(int from, int to) const {
    auto writer = db::SessionWriter::open(path(), session_);
    ASSERT_TRUE(writer) << writer.error().message;
    for (int i = from; i < to; ++i) {
      db::PositionBatch batch = patternBatch(sequence_, i, kSamples);
      if (i == to - 1) {
        batch.events.push_back({batch.position.finishedHostNs, db::Severity::Warning, "crc_error", "sensor",
                                "frame 7: bad CRC", db::EventAction::Ignored});
        db::LinkCountersRecord counters;
        counters.hostTimeNs = batch.position.finishedHostNs;
        counters.bytesReceived = 1000 + static_cast<std::uint64_t>(i);
        counters.crcErrors = 1;
        batch.linkCounters.push_back(counters);
      }
      ASSERT_TRUE((*writer)->writePosition(std::move(batch)));
    }
    ASSERT_TRUE((*writer)->close());
  }

  db::Store readOnly() const {
    auto store = db::Store::openReadOnly(path());
    EXPECT_TRUE(store) << store.error().message;
    return std::move(*store);
  }

  static Request get(std::string target) { return Request{"GET", std::move(target), "127.0.0.1:8080"}; }

  static json bodyOf(const Response& response) {
    EXPECT_EQ(response.contentType, "application/json");
    return json::parse(response.body);
  }

  db::testing::TempDir dir_;
  db::SessionId session_ = 0;
  db::SequenceId sequence_ = 0;
};

// Position 4 of sequence 0 is a reference revisit.
std::optional<PlanFacts> twentyPositions(const db::SessionRecord&) {
  return PlanFacts{20, 20 * kSamples, false, {{0, 4}}};
}

TEST_F(ServeHandlerTest, PagesAndAssetsAreServedFromTheBinary) {
  writePositions(0, 3);
  auto store = readOnly();
  Handler handler(store);
  const Response index = handler.handle(get("/"));
  EXPECT_EQ(index.status, 200);
  EXPECT_EQ(index.contentType, "text/html; charset=utf-8");
  EXPECT_NE(index.body.find("data-page=\"sessions\""), std::string::npos);
  EXPECT_NE(index.body.find("/static/app.js"), std::string::npos);
  EXPECT_EQ(index.body.find("http"), std::string::npos) << "no page loads anything from elsewhere";
  const Response page = handler.handle(get("/sessions/1"));
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("data-session=\"1\""), std::string::npos);
  const Response script = handler.handle(get("/static/app.js"));
  EXPECT_EQ(script.status, 200);
  EXPECT_EQ(script.contentType, "text/javascript; charset=utf-8");
  EXPECT_NE(script.body.find("/api/sessions/"), std::string::npos);
  EXPECT_EQ(script.body.find("innerHTML"), std::string::npos) << "stored text is rendered as text only";
  EXPECT_EQ(handler.handle(get("/static/style.css")).contentType, "text/css; charset=utf-8");
  EXPECT_EQ(handler.handle(get("/static/other.js")).status, 404);
  EXPECT_EQ(handler.handle(get("/api")).status, 200);
}

TEST_F(ServeHandlerTest, SessionsListAndOneSession) {
  writePositions(0, kPositions);
  {
    auto store = db::Store::open(path());
    ASSERT_TRUE(store);
    db::AnalysisRunRecord run;
    run.softwareVersion = "0.2.0";
    run.optionsJson = R"({"method": "optics"})";
    run.resultJson = R"({"schema": 1, "sequences": [{"name": "center-x", "amplitude_px": 0.0123}]})";
    const db::ScurvePointRow point{sequence_, 0, 0.0, 511.25, 0.25, 511.3, 0.05, 0.049, 0.001, std::nullopt};
    ASSERT_TRUE(store->addAnalysisRun(session_, run, std::span(&point, 1), {}));
  }
  auto store = readOnly();
  Handler handler(store, twentyPositions);
  const json list = bodyOf(handler.handle(get("/api/sessions")));
  ASSERT_EQ(list["sessions"].size(), 1u);
  EXPECT_EQ(list["sessions"][0]["id"], session_);
  EXPECT_EQ(list["sessions"][0]["positions_complete"], kPositions);
  EXPECT_EQ(list["sessions"][0]["samples"], kPositions * kSamples);
  EXPECT_EQ(list["sessions"][0]["status"], "running");
  EXPECT_EQ(list["sessions"][0]["live"], true) << "this process holds the lease";

  const json one = bodyOf(handler.handle(get("/api/sessions/1")));
  const db::SessionInfo info = db::testing::exampleSession();
  EXPECT_EQ(one["provenance"]["campaign_file"], info.campaignFileName);
  EXPECT_EQ(one["provenance"]["campaign_text"], info.campaignText);
  EXPECT_EQ(one["provenance"]["notes"], info.notes);
  EXPECT_EQ(one["provenance"]["sensor"]["serial"], "SN042");
  EXPECT_EQ(one["provenance"]["campaign_sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(one["counts"]["positions"], kPositions);
  EXPECT_EQ(one["counts"]["events"], 1);
  EXPECT_EQ(one["plan"]["positions"], 20);
  ASSERT_EQ(one["sequences"].size(), 1u);
  EXPECT_EQ(one["sequences"][0]["scanned_axis"], "outer");
  EXPECT_EQ(one["sequences"][0]["parameters"]["count"], 12);
  ASSERT_EQ(one["analysis_runs"].size(), 1u);
  EXPECT_EQ(one["analysis_runs"][0]["result"]["sequences"][0]["amplitude_px"], 0.0123);
  EXPECT_EQ(one["analysis_runs"][0]["options"]["method"], "optics");
  EXPECT_NE(one["writer"], nullptr);

  const json scurve = bodyOf(handler.handle(get("/api/sessions/1/scurve")));
  ASSERT_EQ(scurve["points"].size(), 1u);
  EXPECT_EQ(scurve["points"][0]["true_px"], 511.25);
  EXPECT_EQ(scurve["points"][0]["error_px"], 0.05);
}

TEST_F(ServeHandlerTest, PositionsSinceKCarryTheStatisticsOfTheStore) {
  writePositions(0, kPositions);
  auto store = readOnly();
  Handler handler(store);
  const json all = bodyOf(handler.handle(get("/api/sessions/1/positions?since=0")));
  ASSERT_EQ(all["positions"].size(), static_cast<std::size_t>(kPositions));
  EXPECT_EQ(all["next"], kPositions);
  EXPECT_EQ(all["more"], false);
  for (int i = 0; i < kPositions; ++i) {
    const json& p = all["positions"][static_cast<std::size_t>(i)];
    const db::PositionBatch batch = patternBatch(sequence_, i, kSamples);
    const db::SampleStats stats = db::summarize(batch.samples);
    EXPECT_EQ(p["index"], i);
    EXPECT_EQ(p["sequence"], 0);
    EXPECT_EQ(p["ordinal"], i);
    EXPECT_EQ(p["outer_deg"], batch.position.commandedOuterDeg);
    EXPECT_EQ(p["samples"], kSamples);
    EXPECT_EQ(p["mean_x_px"], stats.meanXPx);  // the same summarize(): the same bits
    EXPECT_EQ(p["mean_y_px"], stats.meanYPx);
    EXPECT_EQ(p["std_x_px"], stats.stdXPx);
    EXPECT_EQ(p["status"], "complete");
  }
  EXPECT_EQ(all["positions"][0]["role"], nullptr) << "no plan: the role is not known";
  Handler planned(store, twentyPositions);
  const json roles = bodyOf(planned.handle(get("/api/sessions/1/positions?since=3&limit=2")));
  EXPECT_EQ(roles["positions"][0]["role"], "measurement");
  EXPECT_EQ(roles["positions"][1]["role"], "reference");
  const json page = bodyOf(handler.handle(get("/api/sessions/1/positions?since=3&limit=2")));
  ASSERT_EQ(page["positions"].size(), 2u);
  EXPECT_EQ(page["positions"][0]["index"], 3);
  EXPECT_EQ(page["next"], 5);
  EXPECT_EQ(page["more"], true);
  const json beyond = bodyOf(handler.handle(get("/api/sessions/1/positions?since=100")));
  EXPECT_TRUE(beyond["positions"].empty());
  EXPECT_EQ(beyond["next"], 100);
}

TEST_F(ServeHandlerTest, ProgressAndEvents) {
  writePositions(0, kPositions);
  auto store = readOnly();
  Handler handler(store, twentyPositions);
  const json g = bodyOf(handler.handle(get("/api/sessions/1/progress")));
  EXPECT_EQ(g["live"], true);
  EXPECT_EQ(g["positions_complete"], kPositions);
  EXPECT_EQ(g["positions_planned"], 20);
  EXPECT_EQ(g["samples"], kPositions * kSamples);
  EXPECT_EQ(g["samples_planned"], 20 * kSamples);
  EXPECT_EQ(g["warnings"], 1);
  EXPECT_EQ(g["errors"], 0);
  EXPECT_EQ(g["clock"], "steady");
  // The pattern: position i from i s to i + 2 s, so 12 positions span 13 s.
  EXPECT_DOUBLE_EQ(g["elapsed_s"].get<double>(), 13.0);
  EXPECT_DOUBLE_EQ(g["rate_positions_per_min"].get<double>(), 60.0 * 12.0 / 13.0);
  EXPECT_DOUBLE_EQ(g["eta_s"].get<double>(), 13.0 / 12.0 * 8.0);
  EXPECT_DOUBLE_EQ(g["fraction"].get<double>(), 12.0 / 20.0);
  ASSERT_EQ(g["link_counters"].size(), 1u);
  EXPECT_EQ(g["link_counters"][0]["link"], "sensor");
  EXPECT_EQ(g["link_counters"][0]["bytes_received"], 1000 + kPositions - 1);
  EXPECT_EQ(g["link_counters"][0]["crc_errors"], 1);

  const json e = bodyOf(handler.handle(get("/api/sessions/1/events")));
  ASSERT_EQ(e["events"].size(), 1u);
  EXPECT_EQ(e["events"][0]["kind"], "crc_error");
  EXPECT_EQ(e["events"][0]["severity"], "warning");
  EXPECT_EQ(e["events"][0]["action"], "ignored");

  Handler unplanned(store);  // no planner: the plan is unknown, never invented
  const json u = bodyOf(unplanned.handle(get("/api/sessions/1/progress")));
  EXPECT_EQ(u["positions_planned"], nullptr);
  EXPECT_EQ(u["eta_s"], nullptr);
  EXPECT_EQ(u["fraction"], nullptr);
}

TEST_F(ServeHandlerTest, AnEmptySessionHasNoRateYet) {
  auto store = readOnly();
  Handler handler(store, twentyPositions);
  const json g = bodyOf(handler.handle(get("/api/sessions/1/progress")));
  EXPECT_EQ(g["positions"], 0);
  EXPECT_EQ(g["rate_positions_per_min"], nullptr);
  EXPECT_EQ(g["elapsed_s"], nullptr);
  EXPECT_TRUE(bodyOf(handler.handle(get("/api/sessions/1/positions")))["positions"].empty());
  EXPECT_TRUE(bodyOf(handler.handle(get("/api/sessions/1/scurve")))["points"].empty());
}

// A finished session's page is its report; one the report cannot be made of (this fixture's
// bench and campaign texts are fragments) still gets a page, saying why, never an error.
TEST_F(ServeHandlerTest, AFinishedSessionWithoutAReportStillHasAPage) {
  writePositions(0, 3);
  {
    auto store = db::Store::open(path());
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->setSessionStatus(session_, db::SessionStatus::Completed, ""));
  }
  auto store = readOnly();
  Handler handler(store, twentyPositions);
  const Response page = handler.handle(get("/sessions/1"));
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("id=\"no-report\""), std::string::npos) << page.body;
  EXPECT_NE(page.body.find("data-page=\"session\""), std::string::npos);
  const Response rendered = handler.handle(get("/sessions/1/report/index.html"));
  EXPECT_GE(rendered.status, 400) << rendered.body;
  EXPECT_FALSE(bodyOf(rendered)["error"].get<std::string>().empty());
}

TEST_F(ServeHandlerTest, BadIdsAre400AndMissingSessions404) {
  auto store = readOnly();
  Handler handler(store);
  for (const char* bad :
       {"/api/sessions/0", "/api/sessions/abc", "/api/sessions/01", "/api/sessions/-1", "/api/sessions/1e3",
        "/api/sessions/99999999999999999999", "/api/sessions/0/positions", "/sessions/x", "/sessions/0"}) {
    const Response r = handler.handle(get(bad));
    EXPECT_EQ(r.status, 400) << bad;
    EXPECT_NE(bodyOf(r)["error"].get<std::string>().find("session id must be a positive integer"),
              std::string::npos)
        << bad;
  }
  for (const char* missing : {"/api/sessions/99", "/api/sessions/99/positions", "/api/sessions/99/events",
                              "/api/sessions/99/progress", "/api/sessions/99/scurve"}) {
    const Response r = handler.handle(get(missing));
    EXPECT_EQ(r.status, 404) << missing;
    EXPECT_NE(bodyOf(r)["error"].get<std::string>().find("no session 99"), std::string::npos) << missing;
  }
  const Response page = handler.handle(get("/sessions/99"));
  EXPECT_EQ(page.status, 404);
  EXPECT_NE(page.body.find("no session 99"), std::string::npos);
}

TEST_F(ServeHandlerTest, BadPathsAndParameters) {
  auto store = readOnly();
  Handler handler(store);
  for (const char* target : {"/nothing", "/api/nothing", "/api/sessions/1/nothing",
                             "/api/sessions/1/events/2", "/static", "/static/a/b"}) {
    EXPECT_EQ(handler.handle(get(target)).status, 404) << target;
  }
  for (const char* target : {"",
                             "*",
                             "relative",
                             "/../etc/passwd",
                             "/static/../../x",
                             "/api/sessions/",
                             "//",
                             "/%2e%2e/x",
                             "/a b",
                             "/api/sessions?x",
                             "/api/sessions?=1",
                             "/api/sessions/1/positions?since=-1",
                             "/api/sessions/1/positions?since=abc",
                             "/api/sessions/1/positions?since=",
                             "/api/sessions/1/positions?limit=0",
                             "/api/sessions/1/positions?from=3",
                             "/api/sessions/1/events?since=1",
                             "/api/sessions?page=2",
                             "/?x=1",
                             "/api/sessions/+1"}) {
    const Response r = handler.handle(get(target));
    EXPECT_EQ(r.status, 400) << target;
    EXPECT_FALSE(bodyOf(r)["error"].get<std::string>().empty()) << target;
  }
  const json unknown = bodyOf(handler.handle(get("/api/sessions/1/positions?from=3")));
  EXPECT_NE(unknown["error"].get<std::string>().find("since, limit"), std::string::npos);
}

TEST_F(ServeHandlerTest, OnlyGetAndHeadFromALoopbackHost) {
  auto store = readOnly();
  Handler handler(store);
  for (const char* method : {"POST", "PUT", "DELETE", "OPTIONS", "PATCH", "get"}) {
    const Response r = handler.handle(Request{method, "/api/sessions", "127.0.0.1"});
    EXPECT_EQ(r.status, 405) << method;
    ASSERT_FALSE(r.headers.empty());
    EXPECT_EQ(r.headers.back(), (std::pair<std::string, std::string>{"Allow", "GET, HEAD"}));
  }
  EXPECT_EQ(handler.handle(Request{"HEAD", "/api/sessions", "localhost:8080"}).status, 200);
  for (const char* host : {"evil.example", "evil.example:8080", "", "127.0.0.1.evil.example",
                           "localhost.evil", "128.0.0.1", "[::2]:80"}) {
    EXPECT_EQ(handler.handle(Request{"GET", "/api/sessions", host}).status, 403) << host;
  }
  Handler open(store, {}, HandlerOptions{false, 2000});
  EXPECT_EQ(open.handle(Request{"GET", "/api/sessions", "bench-pc.lab:8080"}).status, 200);
}

TEST(ServeHosts, LoopbackNames) {
  for (const char* yes :
       {"localhost", "localhost:80", "127.0.0.1", "127.0.0.1:8080", "127.1.2.3:1", "[::1]", "[::1]:8080"}) {
    EXPECT_TRUE(isLoopbackHost(yes)) << yes;
  }
  for (const char* no : {"", "localhost:", "localhost:x", "127.0.0", "127.0.0.256", "127.0.0.1.", "[::1",
                         "[::1]x", "::1", "10.0.0.1", "example.com"}) {
    EXPECT_FALSE(isLoopbackHost(no)) << no;
  }
}

TEST(ServeListen, AddressesAreValidatedWithOneClearError) {
  auto v4 = parseListenAddress("127.0.0.1:8080");
  ASSERT_TRUE(v4);
  EXPECT_EQ(v4->host, "127.0.0.1");
  EXPECT_EQ(v4->port, 8080);
  EXPECT_TRUE(isLoopbackAddress(*v4));
  auto v6 = parseListenAddress("[::1]:0");
  ASSERT_TRUE(v6);
  EXPECT_EQ(v6->host, "::1");
  EXPECT_EQ(v6->port, 0);
  EXPECT_TRUE(isLoopbackAddress(*v6));
  auto any = parseListenAddress("0.0.0.0:80");
  ASSERT_TRUE(any);
  EXPECT_FALSE(isLoopbackAddress(*any));
  EXPECT_TRUE(parseListenAddress("localhost:0"));
  for (const char* bad : {"", "8080", ":8080", "127.0.0.1:", "127.0.0.1:65536", "127.0.0.1:-1",
                          "127.0.0.1:80x", "::1:8080", "[::1]8080", "example.com:80", "300.0.0.1:80"}) {
    auto parsed = parseListenAddress(bad);
    ASSERT_FALSE(parsed) << bad;
    EXPECT_EQ(parsed.error().code, Errc::Config);
    EXPECT_NE(parsed.error().message.find("--listen '" + std::string(bad) + "'"), std::string::npos)
        << parsed.error().message;
  }
}

TEST_F(ServeHandlerTest, StoredBytesThatAreNotUtf8NeverBreakAResponse) {
  {
    auto store = db::Store::open(path());
    ASSERT_TRUE(store);
    db::SessionInfo info = db::testing::exampleSession();
    info.notes = "caf\xe9 \xff\xfe";  // Latin-1, not UTF-8
    ASSERT_TRUE(store->createSession(info));
  }
  auto store = readOnly();
  Handler handler(store);
  const Response r = handler.handle(get("/api/sessions/2"));
  EXPECT_EQ(r.status, 200);
  EXPECT_NE(bodyOf(r)["provenance"]["notes"].get<std::string>().find("caf"), std::string::npos);
}

// A writer commits positions while the handler reads: every poll sees whole positions, indices
// without gaps or repeats, and the last poll sees all of them.
TEST_F(ServeHandlerTest, ASessionWrittenWhileTheHandlerReadsIt) {
  constexpr int kTotal = 60;
  auto store = readOnly();
  Handler handler(store, twentyPositions);
  std::atomic<bool> written{false};
  std::thread writerThread([&] {
    auto writer = db::SessionWriter::open(path(), session_);
    ASSERT_TRUE(writer) << writer.error().message;
    for (int i = 0; i < kTotal; ++i) {
      ASSERT_TRUE((*writer)->writePosition(patternBatch(sequence_, i, kSamples)));
      if (i % 3 == 0) {
        ASSERT_TRUE((*writer)->flush());
      }
    }
    ASSERT_TRUE((*writer)->close());
    written = true;
  });
  std::int64_t next = 0;
  std::int64_t lastProgress = 0;
  int polls = 0;
  for (;;) {
    const bool finished = written.load();
    const json g = bodyOf(handler.handle(get("/api/sessions/1/progress")));
    EXPECT_GE(g["positions"].get<std::int64_t>(), lastProgress) << "progress never goes back";
    lastProgress = g["positions"];
    const json page =
        bodyOf(handler.handle(get("/api/sessions/1/positions?since=" + std::to_string(next) + "&limit=7")));
    for (const json& p : page["positions"]) {
      EXPECT_EQ(p["index"], next) << "no gap, no repeat";
      EXPECT_EQ(p["samples"], kSamples) << "a position is stored whole";
      ++next;
    }
    ++polls;
    if (finished && !page["more"].get<bool>()) break;
  }
  writerThread.join();
  EXPECT_EQ(next, kTotal);
  EXPECT_GT(polls, 1);
}

}  // namespace
}  // namespace sb::app::serve
