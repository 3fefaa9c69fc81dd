#pragma once
// The web server's content, without the network: one request (method, target, Host header) in,
// one response out, read from the store file or the archive (db::SessionReader). The HTTP layer
// (serve_http.h) only moves bytes, so tests call this directly for every route. Routes and JSON shapes:
// docs/web.md.
//
// Threading: a Handler borrows a Store, which is one connection used by one thread at a time; the
// HTTP layer calls handle() from its single I/O thread only. Every call is a few short read
// transactions of its own: no read transaction is held between requests, so a campaign writing
// the file (WAL) is never held up and every response shows the latest commit.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "db/store.h"
#include "serve_report.h"

namespace sb::app::serve {

struct Request {
  std::string method;  // "GET", "HEAD", ...
  std::string target;  // origin form: "/api/sessions/3/positions?since=10"
  std::string host;    // the Host header, "" when absent
};

struct Response {
  int status = 200;
  std::string contentType;
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  // beyond Content-Type and Content-Length
};

// What the stored campaign plans, for progress and ETA: read from the session's stored campaign
// and bench (the command wires it; see commands_serve.cpp).
struct PlanFacts {
  std::int64_t positions = 0;
  std::int64_t samples = 0;
  bool simulatedClock = false;  // the session's host times are simulated time
  // The plan's reference revisits as (sequence ordinal, position ordinal): a live plot leaves
  // them out of a scan (they sit at the reference position, not on the scan).
  std::set<std::pair<std::int64_t, std::int64_t>> referencePositions;
};
// nullopt: the plan cannot be known (the stored campaign no longer parses, say).
using SessionPlanner = std::function<std::optional<PlanFacts>(const db::SessionRecord&)>;

struct HandlerOptions {
  // Refuse a request whose Host header is not a loopback name (localhost, 127.x.y.z, [::1]):
  // while the server listens on loopback, this stops a web page from another origin reading the
  // store through a DNS name rebound to 127.0.0.1.
  bool loopbackHostsOnly = true;
  std::int64_t maxPositionsPerResponse = 2000;  // the `limit` of a positions request, at most
};

class Handler {
 public:
  // A store file: live pages while a session is written, the report's page once it is not.
  explicit Handler(const db::Store& store, SessionPlanner planner = {}, HandlerOptions options = {});
  // Any reader (the archive): every session's page is its report; the live routes (positions,
  // progress) answer 404, as an archive holds no session being written.
  Handler(const db::SessionReader& reader, const db::Store* liveStore, SessionPlanner planner,
          HandlerOptions options);

  // Never throws; a store error is a 500 / 503 with a JSON body naming it.
  Response handle(const Request& request);

 private:
  struct Target;
  Response route(const Target& target);
  Response sessionsJson();
  Response sessionJson(db::SessionId id);
  Response positionsJson(db::SessionId id, const Target& target);
  Response eventsJson(db::SessionId id);
  Response progressJson(db::SessionId id);
  Response scurveJson(db::SessionId id);
  Response sessionPage(db::SessionId id);
  Response reportFile(db::SessionId id, const std::string& file);
  Result<SessionReport*> reportOf(db::SessionId id);
  std::optional<PlanFacts> planOf(const db::SessionRecord& session);
  bool liveOf(const db::SessionRecord& session) const;

  const db::SessionReader& reader_;
  const db::Store* store_;              // the file's live reads; null on the archive
  std::optional<ReportCache> reports_;  // made on the first report asked for
  SessionPlanner planner_;
  HandlerOptions options_;
  // A session's campaign never changes once stored, so its plan is expanded once.
  std::map<db::SessionId, std::optional<PlanFacts>> plans_;
};

// Whether a Host header names this machine's loopback ("localhost:8080", "127.0.0.1", "[::1]:80").
bool isLoopbackHost(std::string_view host);

}  // namespace sb::app::serve
