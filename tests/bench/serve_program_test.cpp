// `starbench serve` as a program, through a real loopback socket: it prints the URL of port 0,
// serves pages and the API of a store written by `starbench run`, answers bad requests with 4xx
// and keeps serving, serves several clients at once, and stops cleanly on SIGTERM / SIGINT.

#include <gtest/gtest.h>
#include <signal.h>

#include <nlohmann/json.hpp>
#include <string>

#include "bench/program_test_support.h"
#include "bench/serve_test_support.h"

namespace sb::testing {
namespace {

using nlohmann::json;

class ServeProgramTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (programPath().empty()) GTEST_SKIP() << "STARBENCH_EXE is not set (run through ctest)";
  }
  // One completed session of 8 positions on the embedded bench (simulated time: a fraction of a second).
  void runCampaign() {
    dir_.write("short.toml", shortScurveCampaign(8, 4, 0.004));
    const ProgramResult run = runProgram(dir_, {"run", "short.toml", "--db", "store.sqlite", "--quiet"});
    ASSERT_EQ(run.exitCode, 0) << run.err;
  }
  Workdir dir_;
};

TEST_F(ServeProgramTest, ServesTheStoreOfARunThroughALoopbackSocket) {
  runCampaign();
  ServeProgram serve = startServe(dir_, "store.sqlite");
  ASSERT_NE(serve.port, 0);

  const HttpReply list = httpRequest(serve.port, "GET", "/api/sessions");
  ASSERT_EQ(list.status, 200) << list.head;
  EXPECT_EQ(list.header("Content-Type"), "application/json");
  EXPECT_NE(list.header("Content-Security-Policy").find("default-src 'none'"), std::string::npos);
  const json sessions = json::parse(list.body);
  ASSERT_EQ(sessions["sessions"].size(), 1u);
  EXPECT_EQ(sessions["sessions"][0]["status"], "completed");
  EXPECT_EQ(sessions["sessions"][0]["positions_complete"], 8);

  const json session = json::parse(httpRequest(serve.port, "GET", "/api/sessions/1").body);
  EXPECT_EQ(session["provenance"]["operator"], "web tester");
  EXPECT_EQ(session["plan"]["positions"], 8) << "the plan from the stored campaign and bench";
  EXPECT_EQ(session["plan"]["clock"], "simulated");
  ASSERT_EQ(session["analysis_runs"].size(), 1u);
  EXPECT_TRUE(session["analysis_runs"][0]["result"].contains("sequences"));

  const json positions =
      json::parse(httpRequest(serve.port, "GET", "/api/sessions/1/positions?since=0").body);
  EXPECT_EQ(positions["positions"].size(), 8u);
  EXPECT_EQ(positions["positions"][0]["role"], "measurement") << "roles from the stored campaign's plan";
  EXPECT_EQ(positions["live"], false);
  const json progress = json::parse(httpRequest(serve.port, "GET", "/api/sessions/1/progress").body);
  EXPECT_EQ(progress["positions_planned"], 8);
  EXPECT_EQ(progress["samples"], 32);
  EXPECT_FALSE(progress["link_counters"].empty());

  const HttpReply page = httpRequest(serve.port, "GET", "/sessions/1");
  EXPECT_EQ(page.status, 200);
  // A finished session's page is its report, with its figures from this server.
  EXPECT_NE(page.body.find("<div class=\"report\">"), std::string::npos);
  EXPECT_NE(page.body.find("<img src=\"/sessions/1/report/scurve-"), std::string::npos);
  EXPECT_EQ(page.body.find("<svg id=\"scurve\""), std::string::npos) << "no live part for a finished session";
  const HttpReply script = httpRequest(serve.port, "GET", "/static/app.js");
  EXPECT_EQ(script.status, 200);
  EXPECT_EQ(std::to_string(script.body.size()), script.header("Content-Length"));

  const HttpReply head = httpRequest(serve.port, "HEAD", "/static/app.js");
  EXPECT_EQ(head.status, 200);
  EXPECT_EQ(head.header("Content-Length"), script.header("Content-Length"));
  EXPECT_TRUE(head.body.empty());

  serve.program->signal(SIGTERM);
  const ProgramResult end = serve.program->wait();
  EXPECT_EQ(end.exitCode, 0) << end.err;
  EXPECT_NE(end.out.find("starbench serve: stopped"), std::string::npos);
}

TEST_F(ServeProgramTest, BadRequestsGet4xxAndTheServerKeepsServing) {
  runCampaign();
  ServeProgram serve = startServe(dir_, "store.sqlite");
  ASSERT_NE(serve.port, 0);
  EXPECT_EQ(httpRequest(serve.port, "POST", "/api/sessions", "Content-Length: 0\r\n").status, 405);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/api/sessions/abc").status, 400);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/api/sessions/7").status, 404);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/../../etc/passwd").status, 400);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/nothing/here").status, 404);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/", "X-Big: " + std::string(10000, 'a') + "\r\n").status, 431);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/", "Content-Length: 5000\r\n").status, 413);
  {
    ClientSocket socket(serve.port);
    socket.send("this is not HTTP\r\n\r\n");
    EXPECT_EQ(parseReply(socket.receiveAll()).status, 400);
  }
  {
    ClientSocket socket(serve.port);
    socket.send("GET /api/sessions HTTP/1.1\r\nHost: evil.example\r\nConnection: close\r\n\r\n");
    EXPECT_EQ(parseReply(socket.receiveAll()).status, 403) << "a name rebound to 127.0.0.1 is refused";
  }
  EXPECT_EQ(httpRequest(serve.port, "GET", "/api/sessions").status, 200) << "still serving";
  serve.program->signal(SIGINT);
  EXPECT_EQ(serve.program->wait().exitCode, 0);
}

TEST_F(ServeProgramTest, ClientsAreServedConcurrentlyAndIdleOnesDoNotBlockTheOthers) {
  runCampaign();
  ServeProgram serve = startServe(dir_, "store.sqlite");
  ASSERT_NE(serve.port, 0);
  // Connections that have sent nothing, or half a request: an async server serves the rest.
  ClientSocket idle(serve.port);
  ClientSocket half(serve.port);
  half.send("GET /api/sessions HTTP/1.1\r\nHost: 127.0.0.1\r\n");
  ASSERT_TRUE(idle.connected());
  // Keep-alive: three requests on one connection, answered in order.
  ClientSocket keep(serve.port);
  keep.send(
      "GET /api/sessions/1/progress HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
      "GET /api/sessions/1/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
      "GET /api/sessions/1 HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  const std::string three = keep.receiveAll();
  std::size_t replies = 0;
  for (auto at = three.find("HTTP/1.1 200 OK"); at != std::string::npos;
       at = three.find("HTTP/1.1 200 OK", at + 1))
    ++replies;
  EXPECT_EQ(replies, 3u);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/api/sessions").status, 200);
  // Stops with connections still open.
  serve.program->signal(SIGTERM);
  const ProgramResult end = serve.program->wait();
  EXPECT_EQ(end.exitCode, 0) << end.err;
}

TEST_F(ServeProgramTest, ListenAndStoreErrorsAreOneClearLine) {
  const ProgramResult badListen =
      runProgram(dir_, {"serve", "--db", "store.sqlite", "--listen", "localhost"});
  EXPECT_EQ(badListen.exitCode, 2);
  EXPECT_EQ(badListen.err.rfind("starbench serve: --listen 'localhost': no port", 0), 0u) << badListen.err;
  EXPECT_EQ(std::count(badListen.err.begin(), badListen.err.end(), '\n'), 1);

  const ProgramResult missing =
      runProgram(dir_, {"serve", "--db", "absent.sqlite", "--listen", "127.0.0.1:0"});
  EXPECT_EQ(missing.exitCode, 2);
  EXPECT_EQ(missing.err.rfind("starbench serve: store: ", 0), 0u) << missing.err;
  EXPECT_FALSE(std::filesystem::exists(dir_.file("absent.sqlite"))) << "read-only: never creates a store";

  runCampaign();
  ServeProgram first = startServe(dir_, "store.sqlite");
  ASSERT_NE(first.port, 0);
  const ProgramResult inUse = runProgram(
      dir_, {"serve", "--db", "store.sqlite", "--listen", "127.0.0.1:" + std::to_string(first.port)});
  EXPECT_EQ(inUse.exitCode, 1);
  EXPECT_NE(inUse.err.find("cannot listen on 127.0.0.1:" + std::to_string(first.port)), std::string::npos)
      << inUse.err;
  first.program->signal(SIGTERM);
  EXPECT_EQ(first.program->wait().exitCode, 0);
}

}  // namespace
}  // namespace sb::testing
