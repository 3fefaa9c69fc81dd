#pragma once
// The web pages, their script and their style sheet, compiled into the program: the server needs
// no file beside the binary and no network (no CDN). The script renders every stored string with
// textContent, never as HTML, so a note or an event message cannot inject markup.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace sb::app::serve {

struct Asset {
  std::string_view contentType;
  std::string_view body;
};

// "app.js", "style.css", "report.css" (served under /static/); nullopt for any other name.
std::optional<Asset> findAsset(std::string_view name);

std::string indexHtml();  // the sessions list
// One session, live while it is written; `noReport`: why a finished session has no report (shown).
std::string sessionHtml(std::int64_t session, std::string_view noReport = {});
// A session no longer written: the report's body (report_page.h) with a link to its index.html.
std::string finishedSessionHtml(std::int64_t session, std::string_view reportBody);
std::string notFoundHtml(std::string_view message);  // the message HTML-escaped

// The security headers every response carries: the pages load only what this server serves.
inline constexpr std::string_view kContentSecurityPolicy =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; "
    "base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

}  // namespace sb::app::serve
