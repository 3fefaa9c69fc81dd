#pragma once
// A page as a reader's browser sees it: opens one URL in headless Chromium (Debian's chromium,
// chromium-driver and python3-selenium, through tests/support/browser_probe.py) and returns what
// the page showed as JSON, so that a test can assert that every image loaded, no console error
// was logged, and that live values changed over time.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <tl/expected.hpp>
#include <vector>

namespace sb::testing {

struct BrowserProbeRequest {
  std::string url;                       // http://127.0.0.1:PORT/... or file:///...
  std::optional<std::string> waitUntil;  // JS expression; polled until truthy (or timeout)
  double timeoutSeconds = 30.0;
  std::optional<std::string> sample;  // JS expression evaluated `samples` times...
  int samples = 0;
  int sampleIntervalMs = 500;                // ...this far apart
  std::vector<std::string> evals;            // JS expressions evaluated once, after the wait
  std::optional<std::string> screenshotPng;  // viewport screenshot, after the evals
  int width = 1280;
  int height = 900;
};

// The report, as browser_probe.py prints it:
//   http_status (null for file://), title, images: [{src, complete, naturalWidth, naturalHeight}], console:
//   [{level, message}], console_errors: [message...] (level SEVERE: console.error, failed loads, uncaught
//   errors), samples: [value...], eval: [value...].
// The error text when the browser could not start, the page did not load, or waitUntil stayed
// false (the script's stderr).
tl::expected<nlohmann::json, std::string> probeInBrowser(const BrowserProbeRequest& request);

// The file:// URL of a local file (absolute, percent-encoding what a URL may not hold).
std::string fileUrl(const std::string& absolutePath);

}  // namespace sb::testing
