// The browser probe itself, on a page whose answers are known: one image of 4 x 3 pixels, one
// missing image, one console error and a value the page changes over time. The report and serve
// tests trust what the probe says, so it must tell a loaded image from a broken one and see an
// error the page logs.

#include "support/browser_probe.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <fstream>

#include "program_test_support.h"

namespace sb::testing {
namespace {

// The smallest valid 4 x 3 RGB PNG (red, one zlib IDAT), written byte for byte.
void writeTinyPng(const std::filesystem::path& file) {
  const std::array<std::uint8_t, 73> png = {
      0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44,
      0x52, 0x00, 0x00, 0x00, 0x04, 0x00, 0x00, 0x00, 0x03, 0x08, 0x02, 0x00, 0x00, 0x00, 0x3b,
      0x96, 0x39, 0x91, 0x00, 0x00, 0x00, 0x10, 0x49, 0x44, 0x41, 0x54, 0x78, 0xda, 0x63, 0xf8,
      0xcf, 0xc0, 0x00, 0x47, 0x0c, 0x38, 0x39, 0x00, 0xf5, 0x31, 0x0b, 0xf5, 0xdd, 0x7a, 0x54,
      0x0d, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  std::ofstream out(file, std::ios::binary);
  out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
}

TEST(BrowserProbe, ReportsLoadedAndBrokenImagesConsoleErrorsAndValuesOverTime) {
  Workdir dir;
  writeTinyPng(dir.file("tiny.png"));
  dir.write("page.html",
            "<!doctype html><html><head><title>probe</title></head><body>"
            "<img id=ok src=\"tiny.png\"><img id=broken src=\"missing.png\">"
            "<script>window.count = 0; setInterval(function () { window.count++; }, 50);"
            "console.error('known error');</script></body></html>");
  sb::testing::BrowserProbeRequest request;
  request.url = sb::testing::fileUrl(dir.file("page.html").string());
  request.waitUntil = "window.count >= 1";
  request.sample = "window.count";
  request.samples = 2;
  request.sampleIntervalMs = 300;
  request.evals = {"document.title"};
  auto report = sb::testing::probeInBrowser(request);
  ASSERT_TRUE(report) << report.error();
  const nlohmann::json& r = *report;
  EXPECT_EQ(r["eval"][0], "probe");
  ASSERT_EQ(r["images"].size(), 2u);
  EXPECT_EQ(r["images"][0]["naturalWidth"], 4);
  EXPECT_EQ(r["images"][0]["naturalHeight"], 3);
  EXPECT_EQ(r["images"][1]["naturalWidth"], 0);
  ASSERT_EQ(r["samples"].size(), 2u);
  EXPECT_GT(r["samples"][1].get<int>(), r["samples"][0].get<int>());
  bool sawKnownError = false;
  for (const auto& message : r["console_errors"]) {
    sawKnownError = sawKnownError || message.get<std::string>().find("known error") != std::string::npos;
  }
  EXPECT_TRUE(sawKnownError) << r.dump();
}

TEST(BrowserProbe, APageThatDoesNotExistIsAnErrorNotAReport) {
  sb::testing::BrowserProbeRequest request;
  request.url = "http://127.0.0.1:1/nothing-listens-here";
  request.timeoutSeconds = 10;
  auto report = sb::testing::probeInBrowser(request);
  EXPECT_FALSE(report);
}

}  // namespace
}  // namespace sb::testing
