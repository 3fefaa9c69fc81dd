// End-to-end tests of `starbench report`: a small campaign with every procedure of the paper on
// the embedded simulated bench, then the report: its files, the PNGs' sizes (from the IHDR chunk),
// the SVGs, the session's numbers and escaped notes in index.html, a session without a stored
// analysis run (analysed for the report, nothing stored), the --out rules, and the page as
// headless Chromium renders it from the disk; and the same report as `starbench serve` shows it
// (the session's page and the rendered index.html, figures drawn on demand).

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "bench/program_test_support.h"
#include "bench/serve_test_support.h"
#include "db/store.h"
#include "support/browser_probe.h"

namespace sb::testing {
namespace {

namespace fs = std::filesystem;

// Scans of 55 positions (1.1 px), 4 samples each, a 3 x 3 grid, 6 random positions: every section of the
// report, in well under a second of simulated bench.
constexpr const char* kCampaign = R"toml(
[campaign]
name = "report-test"
operator = "A. Tester <lab 3>"
notes = "<script>alert('x')</script> & 'quoted' \"notes\""

[star]
magnitude = 4.0
band_nm = [560, 820]

[sampling]
samples = 4

[[procedure]]
type = "random_positions"
name = "random-error"
count = 6
seed = 3
outer_min_deg = -8.0
outer_max_deg = 8.0
inner_min_deg = -8.0
inner_max_deg = 8.0

[[procedure]]
type = "scurve"
name = "center-x"
axis = "outer"
start_deg = 0.0
step_deg = 0.0004
count = 55

[[procedure]]
type = "scurve"
name = "center-y"
axis = "inner"
start_deg = 0.0
step_deg = 0.0004
count = 55

[[procedure]]
type = "scurve_field"
name = "field-x"
axis = "outer"
field_outer_deg = [4.0]
field_inner_deg = 0.0
start_deg = 0.0
step_deg = 0.0004
count = 55

[[procedure]]
type = "grid"
name = "calibration"
outer_min_deg = -8.0
outer_max_deg = 8.0
outer_step_deg = 8.0
inner_min_deg = -8.0
inner_max_deg = 8.0
inner_step_deg = 8.0
)toml";

struct PngSize {
  bool valid = false;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};

// The PNG signature, then the IHDR chunk first: length 13, "IHDR", width and height big-endian.
PngSize pngSize(const std::string& bytes) {
  static const std::string kSignature("\x89PNG\r\n\x1a\n", 8);
  PngSize size;
  if (bytes.size() < 33 || bytes.compare(0, 8, kSignature) != 0 || bytes.compare(12, 4, "IHDR") != 0)
    return size;
  const auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return v;
  };
  size.valid = be32(8) == 13;
  size.width = be32(16);
  size.height = be32(20);
  return size;
}

// Every <img src="F" width="W" height="H"> of the page.
std::map<std::string, std::pair<std::uint32_t, std::uint32_t>> pageImages(const std::string& html) {
  std::map<std::string, std::pair<std::uint32_t, std::uint32_t>> images;
  const std::regex img(R"re(<img src="([^"]+)" width="(\d+)" height="(\d+)")re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator(); ++it) {
    images[(*it)[1]] = {static_cast<std::uint32_t>(std::stoul((*it)[2])),
                        static_cast<std::uint32_t>(std::stoul((*it)[3]))};
  }
  return images;
}

std::string fixed(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

class ReportProgramTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new Workdir();
    dir_->write("report-test.toml", kCampaign);
    const auto run = runProgram(*dir_, {"run", "report-test.toml", "--quiet"});
    runOk_ = run.exitCode == 0 && run.lastOutLine() == "session 1";
    runErr_ = new std::string(run.err);
    if (!runOk_) return;
    report_ = new ProgramResult(runProgram(*dir_, {"report", "1", "--out", "report"}));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete runErr_;
    delete dir_;
  }
  void SetUp() override {
    ASSERT_TRUE(runOk_) << *runErr_;
    ASSERT_EQ(report_->exitCode, 0) << report_->err;
  }
  static fs::path reportDir() { return dir_->file("report"); }
  static nlohmann::json storedResult() {
    auto store = db::Store::openReadOnly(dir_->file("starbench.sqlite"));
    if (!store) return {};
    auto runs = store->analysisRuns(1);
    if (!runs || runs->empty()) return {};
    return nlohmann::json::parse(runs->back().resultJson);
  }

  static Workdir* dir_;
  static ProgramResult* report_;
  static bool runOk_;
  static std::string* runErr_;
};
Workdir* ReportProgramTest::dir_ = nullptr;
ProgramResult* ReportProgramTest::report_ = nullptr;
bool ReportProgramTest::runOk_ = false;
std::string* ReportProgramTest::runErr_ = nullptr;

TEST_F(ReportProgramTest, WritesEveryFigureAsPngAndSvgOfTheStatedSizeAndThePageLast) {
  const auto lines = report_->outLines();
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(fs::path(lines.back()).filename(), "index.html");
  const std::string html = readFile(reportDir() / "index.html");
  const auto images = pageImages(html);
  // Per scan one S-curve figure (3 scans), the harmonics, Table 2, the random error of the
  // random positions and of the grid, the calibration's vector maps.
  EXPECT_GE(images.size(), 8u) << html.substr(0, 2000);
  for (const auto& name :
       {"scurve-center-x.png", "harmonics.png", "field-table.png", "calibration-residuals.png"})
    EXPECT_TRUE(images.count(name)) << name;
  std::size_t pngs = 0;
  for (const auto& entry : fs::directory_iterator(reportDir())) {
    if (entry.path().extension() == ".png") ++pngs;
  }
  EXPECT_EQ(pngs, images.size()) << "every PNG written is shown on the page";
  for (const auto& [file, size] : images) {
    const auto png = pngSize(readFile(reportDir() / file));
    ASSERT_TRUE(png.valid) << file;
    EXPECT_EQ(png.width, size.first) << file;
    EXPECT_EQ(png.height, size.second) << file;
    const fs::path svg = reportDir() / fs::path(file).replace_extension(".svg");
    const std::string svgText = readFile(svg);
    EXPECT_NE(svgText.find("<svg"), std::string::npos) << svg;
    EXPECT_NE(svgText.find("</svg>"), std::string::npos) << svg;
    EXPECT_NE(html.find("href=\"" + svg.filename().string() + "\""), std::string::npos) << svg;
  }
}

TEST_F(ReportProgramTest, PageHoldsTheSessionsNumbersProvenanceAndThePapersFigures) {
  const std::string html = readFile(reportDir() / "index.html");
  const auto result = storedResult();
  ASSERT_TRUE(result.contains("sequences")) << result.dump();
  for (const auto& s : result["sequences"]) {
    EXPECT_NE(html.find(fixed(s["amplitude_px"].get<double>(), 4)), std::string::npos) << s["name"];
    EXPECT_NE(html.find(fixed(s["std_before_px"].get<double>(), 4)), std::string::npos) << s["name"];
  }
  const auto& calibration = result["calibration"];
  EXPECT_NE(html.find(fixed(calibration["accuracy_arcsec"]["before"]["total"].get<double>(), 3)),
            std::string::npos);
  EXPECT_NE(html.find(fixed(result["random_error"][0]["x_px"].get<double>(), 5)), std::string::npos);

  auto store = db::Store::openReadOnly(dir_->file("starbench.sqlite"));
  ASSERT_TRUE(store);
  auto session = store->session(1);
  ASSERT_TRUE(session);
  EXPECT_NE(html.find(session->campaignSha256), std::string::npos);
  EXPECT_NE(html.find(session->benchSha256), std::string::npos);
  EXPECT_NE(html.find(session->info.sensor.serial), std::string::npos);
  EXPECT_NE(html.find(session->info.turntableIdn), std::string::npos);
  EXPECT_NE(html.find("report-test.toml"), std::string::npos);
  // The paper's Table 2 row at 4 deg and its accuracy before compensation, beside ours.
  EXPECT_NE(html.find("39.6 %"), std::string::npos);
  EXPECT_NE(html.find("4.1"), std::string::npos);
  EXPECT_NE(html.find("0.0036"), std::string::npos);
  EXPECT_EQ(html.find("not stored"), std::string::npos) << "the stored run is shown";
  // Self-contained: no script, nothing fetched from the network.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
}

TEST_F(ReportProgramTest, OperatorAndNotesAreEscaped) {
  const std::string html = readFile(reportDir() / "index.html");
  EXPECT_NE(html.find("A. Tester &lt;lab 3&gt;"), std::string::npos);
  EXPECT_NE(
      html.find("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &#39;quoted&#39; &quot;notes&quot;"),
      std::string::npos);
}

TEST_F(ReportProgramTest, ASessionWithoutAStoredRunIsAnalysedForTheReportAndNothingIsStored) {
  Workdir other;
  fs::copy_file(dir_->file("starbench.sqlite"), other.file("copy.sqlite"));
  const std::string sql =
      "DELETE FROM analysis_scurve_points; DELETE FROM analysis_grid_points; DELETE FROM analysis_runs;";
  ASSERT_EQ(std::system(("sqlite3 '" + other.file("copy.sqlite").string() + "' \"" + sql + "\"").c_str()), 0);
  const auto r = runProgram(other, {"report", "1", "--db", "copy.sqlite", "--out", "r"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("no stored analysis run"), std::string::npos) << r.err;
  const std::string html = readFile(other.file("r") / "index.html");
  EXPECT_NE(html.find("not stored"), std::string::npos);
  // The same numbers as the stored run: the analysis is the same code on the same records.
  const auto result = storedResult();
  EXPECT_NE(html.find(fixed(result["sequences"][0]["amplitude_px"].get<double>(), 4)), std::string::npos);
  auto store = db::Store::openReadOnly(other.file("copy.sqlite"));
  ASSERT_TRUE(store);
  auto runs = store->analysisRuns(1);
  ASSERT_TRUE(runs);
  EXPECT_TRUE(runs->empty());
}

TEST_F(ReportProgramTest, BadOutputDirectoriesAreRefusedWithOneMessage) {
  Workdir other;
  fs::copy_file(dir_->file("starbench.sqlite"), other.file("starbench.sqlite"));
  fs::create_directory(other.file("target"));
  fs::create_directory_symlink(other.file("target"), other.file("link"));
  auto r = runProgram(other, {"report", "1", "--out", "link"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--out link is a symbolic link"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(other.file("target")));

  other.write("file", "x");
  r = runProgram(other, {"report", "1", "--out", "file"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--out file exists and is not a directory"), std::string::npos) << r.err;

  fs::create_directory(other.file("full"));
  other.write("full/keep.txt", "mine");
  r = runProgram(other, {"report", "1", "--out", "full"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--out full is not empty"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  r = runProgram(other, {"report", "1", "--out", "full", "--force"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(readFile(other.file("full/keep.txt")), "mine");
  EXPECT_TRUE(fs::exists(other.file("full/index.html")));

  // A link planted where the page goes is refused even with --force; its target is untouched.
  other.write("victim", "precious");
  fs::remove(other.file("full/index.html"));
  fs::create_symlink(other.file("victim"), other.file("full/index.html"));
  r = runProgram(other, {"report", "1", "--out", "full", "--force"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("symbolic link"), std::string::npos) << r.err;
  EXPECT_EQ(readFile(other.file("victim")), "precious");

  r = runProgram(other, {"report", "9", "--out", "new"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("no session 9"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(other.file("new")));
}

TEST_F(ReportProgramTest, PageRendersFromTheDiskWithEveryImageAndNoConsoleError) {
  sb::testing::BrowserProbeRequest request;
  request.url = sb::testing::fileUrl(fs::absolute(reportDir() / "index.html").string());
  request.waitUntil = "document.readyState === 'complete'";
  request.evals = {"document.images.length", "document.body.innerText.includes('Test report')"};
  request.screenshotPng = (dir_->path() / "report-screenshot.png").string();
  auto probe = sb::testing::probeInBrowser(request);
  ASSERT_TRUE(probe) << probe.error();
  const auto& page = *probe;
  EXPECT_TRUE(page["console_errors"].empty()) << page["console_errors"].dump();
  const auto expected = pageImages(readFile(reportDir() / "index.html"));
  ASSERT_EQ(page["images"].size(), expected.size()) << page.dump();
  for (const auto& img : page["images"]) {
    EXPECT_TRUE(img["complete"].get<bool>()) << img.dump();
    EXPECT_GT(img["naturalWidth"].get<int>(), 0) << img.dump();
    EXPECT_GT(img["naturalHeight"].get<int>(), 0) << img.dump();
  }
  EXPECT_EQ(page["eval"][1], true);
  EXPECT_TRUE(pngSize(readFile(dir_->path() / "report-screenshot.png")).valid);
  // Kept for a person to look at when STARBENCH_REPORT_SCREENSHOT names a file.
  if (const char* keep = std::getenv("STARBENCH_REPORT_SCREENSHOT"); keep && *keep)
    fs::copy_file(dir_->path() / "report-screenshot.png", keep, fs::copy_options::overwrite_existing);
}

// The report's index.html less its one line that names when it was made (and from where).
std::string withoutMadeLine(std::string html) {
  const auto at = html.find("<p class=\"muted\">Sensor ");
  if (at == std::string::npos) return html;
  return html.erase(at, html.find("</p>", at) - at);
}

TEST_F(ReportProgramTest, TheServedSessionPageIsTheReportWithEveryFigureDrawnOnDemand) {
  const auto before = fs::last_write_time(dir_->file("starbench.sqlite"));
  ServeProgram serve = startServe(*dir_, "starbench.sqlite");
  ASSERT_NE(serve.port, 0);
  sb::testing::BrowserProbeRequest request;
  request.url = serve.url + "sessions/1";
  request.waitUntil =
      "document.readyState === 'complete' && Array.from(document.images).every(i => i.complete)";
  request.evals = {"Array.from(document.querySelectorAll('.report h2')).map(h => h.id)",
                   "document.querySelectorAll('.report table').length",
                   "document.querySelectorAll('.report td.paper').length",
                   "document.getElementById('report-link').getAttribute('href')",
                   "document.body.innerText.includes('A. Tester <lab 3>')",
                   "getComputedStyle(document.querySelector('.report td.paper')).backgroundColor"};
  request.screenshotPng = (dir_->path() / "served-report.png").string();
  request.height = 2400;
  auto probe = sb::testing::probeInBrowser(request);
  ASSERT_TRUE(probe) << probe.error();
  const auto& page = *probe;
  EXPECT_EQ(page["http_status"], 200);
  EXPECT_TRUE(page["console_errors"].empty()) << page["console_errors"].dump();
  // Every section of the report: provenance, options, random error, S-curves (with the
  // harmonics' chart), Table 2, the calibration before and after, the events.
  const nlohmann::json sections = page["eval"][0];
  for (const char* id : {"provenance", "analysis", "random", "scurves", "table2", "calibration", "events"}) {
    EXPECT_NE(std::find(sections.begin(), sections.end(), id), sections.end())
        << id << " in " << sections.dump();
  }
  EXPECT_GE(page["eval"][1].get<int>(), 7) << "the report's tables";
  EXPECT_GT(page["eval"][2].get<int>(), 0) << "the paper's values beside the session's";
  EXPECT_EQ(page["eval"][3], "/sessions/1/report/index.html");
  EXPECT_EQ(page["eval"][4], true) << "the operator, escaped";
  EXPECT_EQ(page["eval"][5], "rgb(246, 241, 230)") << "the report's style sheet applies";
  // The figures `report` writes, every one loaded (drawn by the server on demand).
  const auto written = pageImages(readFile(reportDir() / "index.html"));
  ASSERT_EQ(page["images"].size(), written.size()) << page["images"].dump();
  for (const auto& img : page["images"]) {
    EXPECT_GT(img["naturalWidth"].get<int>(), 0) << img.dump();
    const std::string src = img["src"].get<std::string>();
    const std::string name = src.substr(src.rfind('/') + 1);
    ASSERT_EQ(written.count(name), 1u) << src;
    EXPECT_EQ(img["naturalWidth"].get<int>(), static_cast<int>(written.at(name).first)) << src;
  }
  if (const char* keep = std::getenv("STARBENCH_REPORT_SCREENSHOT"); keep && *keep)
    fs::copy_file(dir_->path() / "served-report.png", std::string(keep) + ".served.png",
                  fs::copy_options::overwrite_existing);

  // The rendered report: the page `report` wrote, but for the moment it was made; it opens under
  // the server's policy (its inline style allowed by hash) with every image and no console error.
  const HttpReply rendered = httpRequest(serve.port, "GET", "/sessions/1/report/index.html");
  EXPECT_EQ(rendered.status, 200);
  EXPECT_NE(rendered.header("Content-Security-Policy").find("style-src 'sha256-"), std::string::npos);
  EXPECT_EQ(withoutMadeLine(rendered.body), withoutMadeLine(readFile(reportDir() / "index.html")));
  sb::testing::BrowserProbeRequest own;
  own.url = serve.url + "sessions/1/report/index.html";
  own.waitUntil = "document.readyState === 'complete' && Array.from(document.images).every(i => i.complete)";
  own.evals = {"getComputedStyle(document.querySelector('td.paper')).backgroundColor"};
  auto ownProbe = sb::testing::probeInBrowser(own);
  ASSERT_TRUE(ownProbe) << ownProbe.error();
  EXPECT_TRUE((*ownProbe)["console_errors"].empty()) << (*ownProbe)["console_errors"].dump();
  EXPECT_EQ((*ownProbe)["eval"][0], "rgb(246, 241, 230)") << "the inline style sheet is allowed";
  for (const auto& img : (*ownProbe)["images"]) EXPECT_GT(img["naturalWidth"].get<int>(), 0) << img.dump();

  // An SVG, the same as `report` wrote (PLplot's output, byte for byte but for its date line).
  const HttpReply svg = httpRequest(serve.port, "GET", "/sessions/1/report/harmonics.svg");
  EXPECT_EQ(svg.status, 200);
  EXPECT_EQ(svg.header("Content-Type"), "image/svg+xml");
  EXPECT_NE(svg.body.find("<svg"), std::string::npos);
  // The download: a tar of the directory `report` writes, which tar(1) reads back.
  const HttpReply tar = httpRequest(serve.port, "GET", "/sessions/1/report.tar");
  EXPECT_EQ(tar.status, 200);
  EXPECT_EQ(tar.header("Content-Type"), "application/x-tar");
  EXPECT_NE(tar.header("Content-Disposition").find("session-1-report.tar"), std::string::npos);
  {
    std::ofstream out(dir_->file("download.tar"), std::ios::binary);
    out << tar.body;
  }
  fs::create_directories(dir_->file("unpacked"));
  const std::string untar =
      "tar -xf '" + dir_->file("download.tar").string() + "' -C '" + dir_->file("unpacked").string() + "'";
  ASSERT_EQ(std::system(untar.c_str()), 0) << untar;
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(reportDir())) {
    ++files;
    const fs::path unpacked = dir_->file("unpacked") / "session-1-report" / entry.path().filename();
    ASSERT_TRUE(fs::exists(unpacked)) << unpacked;
    if (entry.path().extension() == ".png") {
      EXPECT_EQ(pngSize(readFile(unpacked)).width, pngSize(readFile(entry.path())).width) << unpacked;
    }
  }
  EXPECT_EQ(
      static_cast<std::size_t>(std::distance(
          fs::directory_iterator(dir_->file("unpacked") / "session-1-report"), fs::directory_iterator())),
      files);
  EXPECT_EQ(withoutMadeLine(readFile(dir_->file("unpacked") / "session-1-report" / "index.html")),
            withoutMadeLine(readFile(reportDir() / "index.html")));

  // Bad names: 404 for a figure the report has not, 400 for a path this server never serves.
  EXPECT_EQ(httpRequest(serve.port, "GET", "/sessions/1/report/nothing.png").status, 404);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/sessions/1/report/..").status, 400);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/sessions/9/report/index.html").status, 404);
  EXPECT_EQ(httpRequest(serve.port, "GET", "/sessions/x/report/index.html").status, 400);
  serve.program->signal(SIGTERM);
  EXPECT_EQ(serve.program->wait().exitCode, 0);
  // Read-only: the store was not written, and nothing was left beside it.
  EXPECT_EQ(fs::last_write_time(dir_->file("starbench.sqlite")), before);
  for (const auto& entry : fs::directory_iterator(dir_->path()))
    EXPECT_EQ(entry.path().filename().string().find("starbench-report-"), std::string::npos) << entry.path();
}

}  // namespace
}  // namespace sb::testing
