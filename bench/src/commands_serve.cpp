// `starbench serve --db FILE|URL [--listen HOST:PORT]`: the store's sessions as local web pages with a
// JSON API behind them, live while a campaign writes a session. Read-only: the store is opened
// read-only and every request is its own short read (docs/web.md).

#include <fmt/core.h>

#include <cstdio>
#include <memory>
#include <string>

#include "acquisition/campaign_config.h"
#include "acquisition/plan.h"
#include "commands.h"
#include "db/archive.h"
#include "serve_handler.h"
#include "serve_http.h"
#include "session_source.h"
#include "signals.h"
#include "wiring.h"

namespace sb::app {
namespace {

constexpr const char* kCommand = "serve";

struct ServeArgs {
  CommonArgs common;
  std::string listen = "127.0.0.1:8080";
};

// The plan of a stored session, from its stored campaign and bench as `resume` reads them; none
// when they no longer parse or expand with this version.
std::optional<serve::PlanFacts> planOfStoredSession(const db::SessionRecord& session) {
  auto bench = storedBench(session.info.benchFileName, session.info.benchText, session.info.softwareVersion);
  if (!bench) return std::nullopt;
  auto campaign = acq::parseCampaignConfig(session.info.campaignText, session.info.campaignFileName, *bench);
  if (!campaign) return std::nullopt;
  auto plan = acq::expandPlan(*campaign, *bench);
  if (!plan) return std::nullopt;
  serve::PlanFacts facts{
      plan->positionCount(), plan->sampleCount(), bench->clock == acq::ClockKind::Simulated, {}};
  for (const auto& sequence : plan->sequences) {
    for (const auto& position : sequence.positions) {
      if (position.role == acq::PositionRole::Reference)
        facts.referencePositions.emplace(sequence.index, position.ordinal);
    }
  }
  return facts;
}

int serveStore(const ServeArgs& args) {
  auto address = serve::parseListenAddress(args.listen);
  if (!address) return reportError(kCommand, address.error());
  // A file is opened as db::Store for the live reads; the archive through its reader.
  std::unique_ptr<db::SessionReader> reader;
  const db::Store* liveStore = nullptr;
  if (db::archive::isArchiveUrl(args.common.dbPath)) {
    auto archive = openSessionReader(args.common.dbPath);
    if (!archive) return reportError(kCommand, archive.error());
    reader = std::move(*archive);
  } else {
    auto store = db::Store::openReadOnly(args.common.dbPath);
    if (!store) return reportError(kCommand, Error{Errc::Config, "store: " + store.error().message});
    auto owned = std::make_unique<db::Store>(std::move(*store));
    liveStore = owned.get();
    reader = std::move(owned);
  }
  serve::HandlerOptions options;
  options.loopbackHostsOnly = serve::isLoopbackAddress(*address);
  serve::Handler handler(*reader, liveStore, planOfStoredSession, options);
  auto server = serve::HttpServer::listen(*address, handler);
  if (!server) return reportError(kCommand, server.error());
  // The first line names the URL (a test or a script reads it, port 0 included).
  fmt::print("starbench serve: {} ({} {}, read-only){}\n", (*server)->url(), liveStore ? "store" : "archive",
             reader->path(), options.loopbackHostsOnly ? "" : "; listening beyond this machine");
  std::fflush(stdout);
  (*server)->run(installStopHandlers());
  fmt::print("starbench serve: stopped\n");
  return kExitOk;
}

}  // namespace

void registerServeCommands(CLI::App& app, CommandRegistry& registry) {
  auto args = std::make_shared<ServeArgs>();
  auto* serve =
      app.add_subcommand("serve", "serve the store's sessions as local web pages (read-only, live)");
  addDbOption(*serve, args->common);
  serve
      ->add_option("--listen", args->listen,
                   "HOST:PORT to listen on; port 0 picks a free one (default: this machine only)")
      ->capture_default_str();
  serve->callback([&registry, args] { registry.select([args] { return serveStore(*args); }); });
}

}  // namespace sb::app
