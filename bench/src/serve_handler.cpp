#include "serve_handler.h"

#include <fmt/format.h>

#include <charconv>
#include <exception>
#include <nlohmann/json.hpp>
#include <string_view>

#include "db/link_counter_columns.h"
#include "report_page.h"
#include "serve_assets.h"

namespace sb::app::serve {

using nlohmann::json;

// The request target split into path segments and query parameters.
struct Handler::Target {
  std::vector<std::string> segments;                       // "/api/sessions/3" -> api, sessions, 3
  std::vector<std::pair<std::string, std::string>> query;  // in order; no percent-decoding needed
  std::string path;
};

namespace {

constexpr const char* kJson = "application/json";
constexpr std::string_view kAllowedPathChars =
    "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-._/";

// Stored text may hold any bytes (a note typed in another encoding): never let them throw.
std::string dump(const json& value) {
  return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

Response jsonResponse(int status, const json& body) {
  Response response;
  response.status = status;
  response.contentType = kJson;
  response.body = dump(body) + "\n";
  response.headers.emplace_back("Cache-Control", "no-store");
  return response;
}

Response errorResponse(int status, std::string message) {
  return jsonResponse(status, json{{"error", std::move(message)}, {"status", status}});
}

int statusFor(const Error& error) {
  switch (error.code) {
    case Errc::NotFound:
      return 404;
    case Errc::InvalidArgument:
      return 400;
    case Errc::Storage:
      return 503;  // most often a lock the busy timeout gave up on: worth retrying
    default:
      return 500;
  }
}

Response storeError(const Error& error) {
  return errorResponse(statusFor(error), error.message);
}

// A positive decimal id with no sign, spaces or leading zeros: "3", never "+3", "03" or "3x".
std::optional<std::int64_t> parseCount(std::string_view text, bool allowZero) {
  if (text.empty() || text.size() > 18) return std::nullopt;
  if (text.size() > 1 && text.front() == '0') return std::nullopt;
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  if (value < 0 || (value == 0 && !allowZero)) return std::nullopt;
  return value;
}

std::optional<std::string> parseTarget(std::string_view raw, std::vector<std::string>& segments,
                                       std::vector<std::pair<std::string, std::string>>& query,
                                       std::string& path) {
  if (raw.empty() || raw.front() != '/') return "the request target must be a path starting with '/'";
  const auto mark = raw.find('?');
  path = std::string(raw.substr(0, mark));
  if (path.find_first_not_of(kAllowedPathChars) != std::string::npos)
    return "the path holds a character this server never serves";
  std::string_view rest = std::string_view(path).substr(1);
  while (!rest.empty()) {
    const auto slash = rest.find('/');
    const std::string_view segment = rest.substr(0, slash);
    if (segment.empty() || segment == "." || segment == "..") return "the path has an empty or dot segment";
    segments.emplace_back(segment);
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
    if (rest.empty()) return "the path has a trailing '/'";
  }
  if (mark == std::string_view::npos) return std::nullopt;
  std::string_view text = raw.substr(mark + 1);
  while (!text.empty()) {
    const auto amp = text.find('&');
    const std::string_view pair = text.substr(0, amp);
    const auto eq = pair.find('=');
    if (pair.empty() || eq == std::string_view::npos || eq == 0)
      return fmt::format("query parameter '{}' is not name=value", pair);
    query.emplace_back(std::string(pair.substr(0, eq)), std::string(pair.substr(eq + 1)));
    if (amp == std::string_view::npos) break;
    text.remove_prefix(amp + 1);
  }
  return std::nullopt;
}

bool isLive(const db::SessionRecord& s) {
  return !s.writerGone && (s.status == db::SessionStatus::Running || s.status == db::SessionStatus::Paused);
}

json optionalJson(const std::optional<double>& v) {
  return v ? json(*v) : json(nullptr);
}
json optionalJson(const std::optional<std::int64_t>& v) {
  return v ? json(*v) : json(nullptr);
}

// Stored JSON text as a value; text that does not parse (a damaged row) is given as a string.
json embeddedJson(const std::string& text) {
  json value = json::parse(text, nullptr, false);
  if (value.is_discarded()) return json(text);
  return value;
}

json sessionListEntry(const db::SessionRecord& s, bool live) {
  return json{{"id", s.id},
              {"status", db::toString(s.status)},
              {"status_reason", s.statusReason},
              {"live", live},
              {"started_utc", s.info.startedUtc},
              {"ended_utc", s.endedUtc ? json(*s.endedUtc) : json(nullptr)},
              {"campaign_file", s.info.campaignFileName},
              {"bench_file", s.info.benchFileName},
              {"operator", s.info.operatorName},
              {"sensor_serial", s.info.sensor.serial}};
}

json positionJson(const db::SessionPosition& p, const std::optional<PlanFacts>& plan) {
  const db::PositionRecord& r = p.position.record;
  const char* role = !plan                                                                 ? nullptr
                     : plan->referencePositions.count({p.sequenceOrdinal, r.ordinal}) != 0 ? "reference"
                                                                                           : "measurement";
  return json{{"index", p.index},
              {"role", role ? json(role) : json(nullptr)},
              {"sequence", p.sequenceOrdinal},
              {"ordinal", r.ordinal},
              {"outer_deg", r.commandedOuterDeg},
              {"inner_deg", r.commandedInnerDeg},
              {"readback_outer_deg", optionalJson(r.readbackOuterDeg)},
              {"readback_inner_deg", optionalJson(r.readbackInnerDeg)},
              {"samples", p.stats.count},
              {"mean_x_px", p.stats.count > 0 ? json(p.stats.meanXPx) : json(nullptr)},
              {"mean_y_px", p.stats.count > 0 ? json(p.stats.meanYPx) : json(nullptr)},
              {"std_x_px", p.stats.count > 1 ? json(p.stats.stdXPx) : json(nullptr)},
              {"std_y_px", p.stats.count > 1 ? json(p.stats.stdYPx) : json(nullptr)},
              {"status", db::toString(r.status)},
              {"attempts", r.attempts}};
}

json linkCountersJson(const db::LinkCountersRecord& c) {
  json out{{"link", c.linkName}, {"host_time_ns", c.hostTimeNs}};
  for (const db::LinkCounterColumn& column : db::kLinkCounterColumns) {
    out[std::string(column.name)] = c.*column.member;
  }
  return out;
}

Response page(std::string html) {
  Response response;
  response.contentType = "text/html; charset=utf-8";
  response.body = std::move(html);
  response.headers.emplace_back("Cache-Control", "no-store");
  return response;
}

Response notFoundPage(const std::string& message) {
  Response response = page(notFoundHtml(message));
  response.status = 404;
  return response;
}

// Refuses any query parameter a route does not take, so that a typo is an answer, not ignored.
std::optional<Response> refuseUnknown(const std::vector<std::pair<std::string, std::string>>& query,
                                      std::initializer_list<std::string_view> known, std::string_view route) {
  for (const auto& [name, value] : query) {
    bool found = false;
    for (std::string_view k : known) found = found || name == k;
    if (!found) {
      std::string list;
      for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      return errorResponse(400, fmt::format("{} takes no parameter '{}'{}", route, name,
                                            list.empty() ? std::string() : " (it takes: " + list + ")"));
    }
  }
  return std::nullopt;
}

// The live routes on a reader that holds no session being written (the archive).
Response notLive(const db::SessionReader& reader, db::SessionId id, std::string_view route) {
  if (auto found = reader.checkSession(id); !found) return storeError(found.error());
  return errorResponse(404,
                       fmt::format("/api/sessions/{}/{} is served on a store file; {} holds finished copies "
                                   "(see /api/sessions/{})",
                                   id, route, reader.path(), id));
}

}  // namespace

bool isLoopbackHost(std::string_view host) {
  std::string_view name = host;
  if (name.starts_with('[')) {
    const auto close = name.find(']');
    if (close == std::string_view::npos) return false;
    const std::string_view port = name.substr(close + 1);
    if (!port.empty() && (port.front() != ':' || !parseCount(port.substr(1), true))) return false;
    return name.substr(1, close - 1) == "::1";
  }
  if (const auto colon = name.rfind(':'); colon != std::string_view::npos) {
    if (!parseCount(name.substr(colon + 1), true)) return false;
    name = name.substr(0, colon);
  }
  if (name == "localhost") return true;
  // 127.0.0.0/8 in dotted decimal, four parts of 0..255.
  if (!name.starts_with("127.")) return false;
  int parts = 0;
  while (!name.empty()) {
    const auto dot = name.find('.');
    const auto part = parseCount(name.substr(0, dot), true);
    if (!part || *part > 255) return false;
    ++parts;
    if (dot == std::string_view::npos) break;
    name.remove_prefix(dot + 1);
    if (name.empty()) return false;
  }
  return parts == 4;
}

Handler::Handler(const db::Store& store, SessionPlanner planner, HandlerOptions options)
    : Handler(store, &store, std::move(planner), options) {}

Handler::Handler(const db::SessionReader& reader, const db::Store* liveStore, SessionPlanner planner,
                 HandlerOptions options)
    : reader_(reader), store_(liveStore), planner_(std::move(planner)), options_(options) {}

bool Handler::liveOf(const db::SessionRecord& session) const {
  return store_ != nullptr && isLive(session);
}

Response Handler::handle(const Request& request) {
  try {
    if (request.method != "GET" && request.method != "HEAD") {
      Response response =
          errorResponse(405, fmt::format("method {} is not served: GET and HEAD only", request.method));
      response.headers.emplace_back("Allow", "GET, HEAD");
      return response;
    }
    if (options_.loopbackHostsOnly && !isLoopbackHost(request.host)) {
      return errorResponse(
          403, fmt::format("Host '{}' is not this machine's loopback: this server answers local pages only",
                           request.host));
    }
    Target target;
    if (auto bad = parseTarget(request.target, target.segments, target.query, target.path))
      return errorResponse(400, *bad);
    return route(target);
  } catch (const std::exception& e) {
    // Nothing below is expected to throw (JSON of stored values, strings); if it does, the
    // client gets an answer and the server keeps serving.
    return errorResponse(500, fmt::format("internal error: {}", e.what()));
  }
}

Response Handler::route(const Target& target) {
  const auto& s = target.segments;
  const auto sessionId = [&](std::size_t at) -> std::optional<db::SessionId> {
    return parseCount(s[at], false);
  };
  const auto badId = [&](std::size_t at) {
    return errorResponse(400, fmt::format("session id must be a positive integer, not '{}'", s[at]));
  };
  if (s.empty()) {
    if (auto refused = refuseUnknown(target.query, {}, "/")) return *refused;
    return page(indexHtml());
  }
  if (s[0] == "static" && s.size() == 2) {
    if (const auto asset = findAsset(s[1])) {
      Response response;
      response.contentType = std::string(asset->contentType);
      response.body = std::string(asset->body);
      // Served from the binary: the same program always serves the same bytes.
      response.headers.emplace_back("Cache-Control", "no-cache");
      return response;
    }
    return errorResponse(404, fmt::format("no such file: {}", target.path));
  }
  if (s[0] == "sessions" && s.size() == 2) {
    const auto id = sessionId(1);
    if (!id) return badId(1);
    if (auto refused = refuseUnknown(target.query, {}, "a session's page")) return *refused;
    return sessionPage(*id);
  }
  if (s[0] == "sessions" && s.size() == 3 && s[2] == "report.tar") {
    const auto id = sessionId(1);
    if (!id) return badId(1);
    if (auto refused = refuseUnknown(target.query, {}, "a session's report")) return *refused;
    return reportFile(*id, s[2]);
  }
  if (s[0] == "sessions" && s.size() == 4 && s[2] == "report") {
    const auto id = sessionId(1);
    if (!id) return badId(1);
    if (auto refused = refuseUnknown(target.query, {}, "a session's report")) return *refused;
    return reportFile(*id, s[3]);
  }
  if (s[0] == "api") {
    if (s.size() == 1) {
      return jsonResponse(200, json{{"routes",
                                     {"/api/sessions", "/api/sessions/N", "/api/sessions/N/positions?since=K",
                                      "/api/sessions/N/progress", "/api/sessions/N/events",
                                      "/api/sessions/N/scurve", "/sessions/N/report/index.html"}},
                                    {"docs", "docs/web.md"}});
    }
    if (s[1] == "sessions") {
      if (s.size() == 2) {
        if (auto refused = refuseUnknown(target.query, {}, "/api/sessions")) return *refused;
        return sessionsJson();
      }
      const auto id = sessionId(2);
      if (!id) return badId(2);
      if (s.size() == 3) {
        if (auto refused = refuseUnknown(target.query, {}, "/api/sessions/N")) return *refused;
        return sessionJson(*id);
      }
      if (s.size() == 4) {
        if (s[3] == "positions") return positionsJson(*id, target);
        std::optional<Response> refused = refuseUnknown(target.query, {}, "/api/sessions/N/" + s[3]);
        if (s[3] == "events") return refused ? *refused : eventsJson(*id);
        if (s[3] == "progress") return refused ? *refused : progressJson(*id);
        if (s[3] == "scurve") return refused ? *refused : scurveJson(*id);
      }
    }
    return errorResponse(404, fmt::format("no such API route: {} (the routes: /api)", target.path));
  }
  return notFoundPage(fmt::format("Nothing is served at {}.", target.path));
}

Response Handler::sessionsJson() {
  auto sessions = reader_.sessions();
  if (!sessions) return storeError(sessions.error());
  json list = json::array();
  for (const auto& s : *sessions) {
    json entry = sessionListEntry(s, liveOf(s));
    if (store_ != nullptr) {
      auto progress = store_->progress(s.id);
      if (!progress) return storeError(progress.error());
      entry["positions"] = progress->positions;
      entry["positions_complete"] = progress->positionsComplete;
      entry["samples"] = progress->samples;
    } else {
      auto summary = reader_.summary(s.id);
      if (!summary) return storeError(summary.error());
      entry["positions"] = summary->positions;
      entry["positions_complete"] = summary->positionsComplete;
      entry["samples"] = summary->samples;
    }
    list.push_back(std::move(entry));
  }
  return jsonResponse(200, json{{"store", reader_.path()}, {"sessions", std::move(list)}});
}

Response Handler::sessionJson(db::SessionId id) {
  auto summary = reader_.summary(id);
  if (!summary) return storeError(summary.error());
  const db::SessionRecord& s = summary->session;
  json body = sessionListEntry(s, liveOf(s));
  body["uuid"] = s.uuid;
  body["writer"] =
      s.lease && !s.writerGone
          ? json{{"pid", s.lease->pid}, {"host", s.lease->host}, {"since_utc", s.lease->startedUtc}}
          : json(nullptr);
  body["provenance"] = json{{"campaign_file", s.info.campaignFileName},
                            {"campaign_sha256", s.campaignSha256},
                            {"campaign_text", s.info.campaignText},
                            {"bench_file", s.info.benchFileName},
                            {"bench_sha256", s.benchSha256},
                            {"bench_text", s.info.benchText},
                            {"software_version", s.info.softwareVersion},
                            {"operator", s.info.operatorName},
                            {"notes", s.info.notes},
                            {"turntable_idn", s.info.turntableIdn},
                            {"star_simulator_idn", s.info.starSimulatorIdn},
                            {"sensor",
                             {{"model", s.info.sensor.model},
                              {"serial", s.info.sensor.serial},
                              {"frame_rate_hz", s.info.sensor.frameRateHz},
                              {"exposure_us", s.info.sensor.exposureUs}}}};
  body["counts"] = json{{"sequences", summary->sequences},
                        {"positions", summary->positions},
                        {"positions_complete", summary->positionsComplete},
                        {"positions_failed", summary->positionsFailed},
                        {"samples", summary->samples},
                        {"raw_windows", summary->rawWindows},
                        {"health_frames", summary->healthFrames},
                        {"link_counter_snapshots", summary->linkCounterSnapshots},
                        {"clock_estimates", summary->clockEstimates},
                        {"events", summary->events},
                        {"analysis_runs", summary->analysisRuns},
                        {"analysis_results", summary->analysisResults}};
  const auto plan = planOf(s);
  body["plan"] = plan ? json{{"positions", plan->positions},
                             {"samples", plan->samples},
                             {"clock", plan->simulatedClock ? "simulated" : "steady"}}
                      : json(nullptr);
  std::vector<db::SequenceRecord> sequences;
  if (store_ != nullptr) {
    auto records = store_->sequenceRecords(id);
    if (!records) return storeError(records.error());
    sequences = std::move(*records);
  } else {
    auto summaries = reader_.sequences(id);
    if (!summaries) return storeError(summaries.error());
    for (auto& q : *summaries) sequences.push_back(std::move(q.sequence));
  }
  json sequenceList = json::array();
  for (const auto& q : sequences) {
    sequenceList.push_back(json{{"id", q.id},
                                {"ordinal", q.info.ordinal},
                                {"procedure", q.info.procedureName},
                                {"scanned_axis", q.info.scannedAxis},
                                {"parameters", embeddedJson(q.info.parametersJson)}});
  }
  body["sequences"] = std::move(sequenceList);
  auto runs = reader_.analysisRuns(id);
  if (!runs) return storeError(runs.error());
  json runList = json::array();
  for (const auto& r : *runs) {
    runList.push_back(json{{"id", r.id},
                           {"created_utc", r.createdUtc},
                           {"software_version", r.softwareVersion},
                           {"options", embeddedJson(r.optionsJson)},
                           {"result_schema", r.resultSchema},
                           {"model_source", r.modelSource},
                           {"result", embeddedJson(r.resultJson)}});
  }
  body["analysis_runs"] = std::move(runList);
  auto results = reader_.analysisResults(id);
  if (!results) return storeError(results.error());
  json resultList = json::array();
  for (const auto& r : *results) {
    resultList.push_back(json{{"id", r.id},
                              {"sequence_id", optionalJson(r.sequenceId)},
                              {"kind", r.kind},
                              {"created_utc", r.createdUtc},
                              {"result", embeddedJson(r.resultJson)}});
  }
  body["analysis_results"] = std::move(resultList);
  return jsonResponse(200, body);
}

Response Handler::positionsJson(db::SessionId id, const Target& target) {
  if (auto refused = refuseUnknown(target.query, {"since", "limit"}, "/api/sessions/N/positions"))
    return *refused;
  std::int64_t since = 0;
  std::int64_t limit = options_.maxPositionsPerResponse;
  for (const auto& [name, value] : target.query) {
    const auto parsed = parseCount(value, name == "since");
    if (!parsed) {
      return errorResponse(400, fmt::format("{} must be a {} integer, not '{}'", name,
                                            name == "since" ? "non-negative" : "positive", value));
    }
    if (name == "since") since = *parsed;
    if (name == "limit") limit = std::min(*parsed, options_.maxPositionsPerResponse);
  }
  if (store_ == nullptr) return notLive(reader_, id, "positions");
  // The status first: a session that is no longer live when read here has all its positions in
  // the read below, so a client that sees live = false after reading up to `next` has them all.
  auto session = store_->session(id);
  if (!session) return storeError(session.error());
  auto positions = store_->positionsSince(id, since, limit);
  if (!positions) return storeError(positions.error());
  json list = json::array();
  const auto plan = planOf(*session);
  for (const auto& p : *positions) list.push_back(positionJson(p, plan));
  const auto count = static_cast<std::int64_t>(positions->size());
  return jsonResponse(200, json{{"session", id},
                                {"live", liveOf(*session)},
                                {"status", db::toString(session->status)},
                                {"since", since},
                                {"next", since + count},
                                {"more", count == limit},
                                {"positions", std::move(list)}});
}

Response Handler::eventsJson(db::SessionId id) {
  if (auto found = reader_.checkSession(id); !found) return storeError(found.error());
  auto events = reader_.events(id);
  if (!events) return storeError(events.error());
  json list = json::array();
  for (const auto& e : *events) {
    list.push_back(json{{"id", e.id},
                        {"position_id", optionalJson(e.positionId)},
                        {"host_time_ns", e.event.hostTimeNs},
                        {"severity", db::toString(e.event.severity)},
                        {"kind", e.event.kind},
                        {"device", e.event.device},
                        {"message", e.event.message},
                        {"action", db::toString(e.event.action)}});
  }
  return jsonResponse(200, json{{"session", id}, {"events", std::move(list)}});
}

Response Handler::progressJson(db::SessionId id) {
  if (store_ == nullptr) return notLive(reader_, id, "progress");
  auto session = store_->session(id);
  if (!session) return storeError(session.error());
  auto progress = store_->progress(id);
  if (!progress) return storeError(progress.error());
  const auto plan = planOf(*session);
  json body{{"session", id},
            {"status", db::toString(session->status)},
            {"status_reason", session->statusReason},
            {"live", liveOf(*session)},
            {"positions", progress->positions},
            {"positions_complete", progress->positionsComplete},
            {"positions_failed", progress->positionsFailed},
            {"positions_planned", plan ? json(plan->positions) : json(nullptr)},
            {"samples", progress->samples},
            {"samples_planned", plan ? json(plan->samples) : json(nullptr)},
            {"clock", plan ? json(plan->simulatedClock ? "simulated" : "steady") : json(nullptr)},
            {"warnings", progress->warningEvents},
            {"errors", progress->errorEvents}};
  json links = json::array();
  for (const auto& c : progress->linkCounters) links.push_back(linkCountersJson(c));
  body["link_counters"] = std::move(links);
  body["fraction"] = nullptr;
  body["elapsed_s"] = nullptr;
  body["rate_positions_per_min"] = nullptr;
  body["eta_s"] = nullptr;
  if (plan && plan->positions > 0) {
    body["fraction"] =
        static_cast<double>(progress->positionsComplete) / static_cast<double>(plan->positions);
  }
  if (progress->firstStartedHostNs && progress->lastFinishedHostNs && progress->positions > 0) {
    // On the runner's clock, from the first position's start to the last one's end: the pace of
    // measuring (a pause or a resume's gap counts in it).
    const double elapsed =
        static_cast<double>(*progress->lastFinishedHostNs - *progress->firstStartedHostNs) * 1e-9;
    body["elapsed_s"] = elapsed;
    if (elapsed > 0.0) {
      const double perPosition = elapsed / static_cast<double>(progress->positions);
      body["rate_positions_per_min"] = 60.0 / perPosition;
      if (plan && liveOf(*session)) {
        const auto remaining = std::max<std::int64_t>(0, plan->positions - progress->positionsComplete);
        body["eta_s"] = perPosition * static_cast<double>(remaining);
      }
    }
  }
  return jsonResponse(200, body);
}

Response Handler::scurveJson(db::SessionId id) {
  if (auto found = reader_.checkSession(id); !found) return storeError(found.error());
  auto runs = reader_.analysisRuns(id);
  if (!runs) return storeError(runs.error());
  json body{{"session", id}, {"run", nullptr}, {"points", json::array()}};
  if (runs->empty()) return jsonResponse(200, body);
  const db::AnalysisRunRecord& latest = runs->back();
  auto points = reader_.analysisRunPoints(latest.id);
  if (!points) return storeError(points.error());
  body["run"] = latest.id;
  for (const auto& p : points->scurve) {
    body["points"].push_back(json{{"sequence_id", p.sequenceId},
                                  {"position_ordinal", p.positionOrdinal},
                                  {"commanded_deg", p.commandedDeg},
                                  {"true_px", p.truePx},
                                  {"true_subpixel", p.trueSubPixel},
                                  {"measured_px", p.measuredPx},
                                  {"error_px", p.errorPx},
                                  {"fitted_px", p.fittedPx},
                                  {"compensated_error_px", p.compensatedErrorPx}});
  }
  return jsonResponse(200, body);
}

Response Handler::sessionPage(db::SessionId id) {
  auto session = reader_.session(id);
  if (!session) {
    if (session.error().code == Errc::NotFound) return notFoundPage(session.error().message);
    return storeError(session.error());
  }
  if (liveOf(*session)) return page(sessionHtml(id));
  auto report = reportOf(id);
  // A session the report cannot be made of (its stored bench or campaign no longer reads, no
  // position to analyse) still has a page: the stored record as the live page shows it.
  if (!report) return page(sessionHtml(id, report.error().message));
  const std::string base = fmt::format("/sessions/{}/report/", id);
  return page(finishedSessionHtml(id, report::reportBodyHtml((*report)->data, (*report)->charts, base)));
}

Result<SessionReport*> Handler::reportOf(db::SessionId id) {
  if (!reports_) {
    auto made = ReportCache::make();
    if (!made) return tl::unexpected(made.error());
    reports_.emplace(std::move(*made));
  }
  return reports_->report(reader_, id);
}

Response Handler::reportFile(db::SessionId id, const std::string& file) {
  auto session = reader_.session(id);
  if (!session) return storeError(session.error());
  // A session being written has no report yet: its page is the live one.
  if (liveOf(*session)) {
    return errorResponse(404,
                         fmt::format("session {} is being written: its report is made once it ends", id));
  }
  auto report = reportOf(id);
  if (!report) return storeError(report.error());
  if (file == "index.html") {
    Response response = page(report::buildReportPage((*report)->data, (*report)->charts).html);
    response.headers.emplace_back("Content-Security-Policy", reportPagePolicy(report::reportStyleSheet()));
    return response;
  }
  if (file == "report.tar") {
    auto tar = reports_->archive(**report);
    if (!tar) return storeError(tar.error());
    Response response;
    response.contentType = "application/x-tar";
    response.body = std::move(*tar);
    response.headers.emplace_back("Content-Disposition",
                                  fmt::format("attachment; filename=\"session-{}-report.tar\"", id));
    response.headers.emplace_back("Cache-Control", "no-store");
    return response;
  }
  auto bytes = reports_->image(**report, file);
  if (!bytes) return storeError(bytes.error());
  Response response;
  response.contentType = file.ends_with(".svg") ? "image/svg+xml" : "image/png";
  response.body = std::move(*bytes);
  response.headers.emplace_back("Cache-Control", "no-cache");
  return response;
}

std::optional<PlanFacts> Handler::planOf(const db::SessionRecord& session) {
  if (!planner_) return std::nullopt;
  const auto at = plans_.find(session.id);
  if (at != plans_.end()) return at->second;
  auto plan = planner_(session);
  plans_.emplace(session.id, plan);
  return plan;
}

}  // namespace sb::app::serve
