// Seed study of the simulated lab sensor on the real program: for each seed, `starbench run` of the
// paper's section 4 procedures (configs/campaigns/paper.toml without the calibration grid and the
// reference revisits, which these figures do not use) on the embedded bench with [bench] seed
// changed, then the paper's method on the stored session: true positions from the turntable angles
// (extractScurveOptics with the bench geometry), the centre x scan's sine as the model for every
// Table 2 row, random error = mean over the random positions of the per-position std.
//   study_lab_sensor_campaign STARBENCH_EXE SOURCE_DIR [seeds=5] [first=20130421] [bench=FILE]
// Prints one row per seed, the mean and the spread (sample std), beside the paper's figures; exit 1
// when the mean misses an acceptance band (every Table 2 row within 0.004 px, centre improvement
// 35 .. 52 %, random error 0.0032 .. 0.0040 px).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "acquisition/bench_config.h"
#include "analysis/compensation.h"
#include "analysis/scurve.h"
#include "bench/program_test_support.h"
#include "db/replay.h"
#include "db/store.h"

using namespace sb;

namespace {

constexpr double kFields[] = {0.0, 0.5, 2.0, 4.0, 6.0, 8.0};
constexpr double kPaperBefore[] = {0.048, 0.047, 0.048, 0.048, 0.050, 0.056};
constexpr double kPaperAfter[] = {0.027, 0.027, 0.028, 0.029, 0.031, 0.036};

std::string readAll(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// paper.toml without [reference] and without the grid procedure.
std::string campaignText(const std::filesystem::path& sourceDir) {
  std::string text = readAll(sourceDir / "configs/campaigns/paper.toml");
  const auto ref = text.find("[reference]");
  const auto refEnd = text.find("[[procedure]]", ref);
  text.erase(ref, refEnd - ref);
  const auto grid = text.find("[[procedure]]\ntype = \"grid\"");
  if (grid != std::string::npos) text.erase(grid);
  return text;
}

struct Figures {
  double before[6] = {}, after[6] = {};
  double centreYBefore = 0, centreYAfter = 0;
  double randomX = 0, randomY = 0;
  double improvement() const { return 100.0 * (before[0] - after[0]) / before[0]; }
};

analysis::ScurveExtraction extract(const std::vector<const db::ReplayPoint*>& pts, analysis::ScanAxis axis,
                                   const analysis::BenchGeometry& geometry) {
  std::vector<analysis::ScanPosition> scan;
  const bool outer = axis == analysis::ScanAxis::Outer;
  for (const auto* p : pts) {
    scan.push_back({outer ? p->commandedOuterDeg : p->commandedInnerDeg,
                    outer ? p->commandedInnerDeg : p->commandedOuterDeg,
                    outer ? p->stats.meanXPx : p->stats.meanYPx, outer ? p->stats.stdXPx : p->stats.stdYPx,
                    p->stats.count});
  }
  auto e = analysis::extractScurveOptics(scan, axis, geometry);
  if (!e) throw std::runtime_error(e.error().describe());
  return *e;
}

Figures analyse(const std::filesystem::path& dbPath, db::SessionId session, const acq::BenchConfig& bench) {
  auto store = db::Store::openReadOnly(dbPath);
  if (!store) throw std::runtime_error(store.error().describe());
  auto sequences = db::replay(*store, session);
  if (!sequences) throw std::runtime_error(sequences.error().describe());
  const auto geometry = acq::benchGeometry(bench).value();  // the program's own optics truth

  Figures f;
  std::vector<analysis::ScurveExtraction> xScans;  // centre, then the field points in order
  for (const auto& seq : *sequences) {
    std::vector<const db::ReplayPoint*> pts;
    for (const auto& p : seq.points) pts.push_back(&p);
    if (seq.procedureName == "random-error") {
      for (const auto* p : pts) {
        f.randomX += p->stats.stdXPx / static_cast<double>(pts.size());
        f.randomY += p->stats.stdYPx / static_cast<double>(pts.size());
      }
    } else if (seq.procedureName == "center-y") {
      const auto e = extract(pts, analysis::ScanAxis::Inner, geometry);
      const auto fit = analysis::fitScurve(e).value();
      f.centreYBefore = e.errorStdPx;
      f.centreYAfter = analysis::compensateScurve(e, fit.model()).value().stdAfterPx;
    } else if (seq.procedureName == "center-x" || seq.procedureName.rfind("field-x", 0) == 0) {
      // A field procedure may be one sequence of several scans: split where the angle jumps back.
      std::vector<const db::ReplayPoint*> run;
      for (const auto* p : pts) {
        if (!run.empty() && std::abs(p->commandedOuterDeg - run.back()->commandedOuterDeg) > 0.01) {
          xScans.push_back(extract(run, analysis::ScanAxis::Outer, geometry));
          run.clear();
        }
        run.push_back(p);
      }
      if (!run.empty()) xScans.push_back(extract(run, analysis::ScanAxis::Outer, geometry));
    }
  }
  if (xScans.size() != 6)
    throw std::runtime_error("expected 6 x scans, got " + std::to_string(xScans.size()));
  const auto centreModel = analysis::fitScurve(xScans[0]).value().model();
  for (int i = 0; i < 6; ++i) {
    f.before[i] = xScans[static_cast<std::size_t>(i)].errorStdPx;
    f.after[i] =
        analysis::compensateScurve(xScans[static_cast<std::size_t>(i)], centreModel).value().stdAfterPx;
  }
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s STARBENCH_EXE SOURCE_DIR [seeds=N] [first=S] [bench=FILE]\n", argv[0]);
    return 2;
  }
  setenv("STARBENCH_EXE", argv[1], 1);
  const std::filesystem::path sourceDir = argv[2];
  int seeds = 5;
  std::uint64_t first = 20130421;
  std::filesystem::path benchFile = sourceDir / "configs/benches/sim.toml";
  for (int i = 3; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("seeds=", 0) == 0) seeds = std::atoi(a.c_str() + 6);
    if (a.rfind("first=", 0) == 0) first = std::strtoull(a.c_str() + 6, nullptr, 10);
    if (a.rfind("bench=", 0) == 0) benchFile = a.substr(6);
  }
  const std::string benchBase = readAll(benchFile);
  const std::string campaign = campaignText(sourceDir);
  std::vector<Figures> all;
  for (int s = 0; s < seeds; ++s) {
    const std::uint64_t seed = first + static_cast<std::uint64_t>(s);
    const std::string benchText =
        std::regex_replace(benchBase, std::regex("\nseed = [0-9]+"), "\nseed = " + std::to_string(seed));
    testing::Workdir dir;
    dir.write("bench.toml", benchText);
    dir.write("campaign.toml", campaign);
    const auto result = testing::runProgram(
        dir, {"run", "campaign.toml", "--bench", "bench.toml", "--quiet", "--db", "s.sqlite"});
    if (result.exitCode != 0) {
      std::fprintf(stderr, "seed %llu: starbench run exit %d\n%s\n", static_cast<unsigned long long>(seed),
                   result.exitCode, result.err.c_str());
      return 1;
    }
    const auto bench = acq::parseBenchConfig(benchText, "bench.toml").value();
    const auto session = std::stoll(result.lastOutLine().substr(result.lastOutLine().rfind(' ') + 1));
    const auto f = analyse(dir.file("s.sqlite"), session, bench);
    all.push_back(f);
    std::printf("seed %llu:", static_cast<unsigned long long>(seed));
    for (int i = 0; i < 6; ++i) std::printf(" %.1f %.4f/%.4f", kFields[i], f.before[i], f.after[i]);
    std::printf(" | impr %.1f%% | y %.4f/%.4f | random %.4f %.4f\n", f.improvement(), f.centreYBefore,
                f.centreYAfter, f.randomX, f.randomY);
    std::fflush(stdout);
  }
  const auto stats = [&](auto get, double& mean, double& sd) {
    mean = 0;
    for (const auto& f : all) mean += get(f) / static_cast<double>(all.size());
    double ss = 0;
    for (const auto& f : all) ss += (get(f) - mean) * (get(f) - mean);
    sd = all.size() > 1 ? std::sqrt(ss / static_cast<double>(all.size() - 1)) : 0.0;
  };
  bool ok = true;
  std::printf("\n| figure | paper | first seed | mean of %d seeds +- std |\n|---|---|---|---|\n", seeds);
  for (int i = 0; i < 6; ++i) {
    double m, sd, ma, sda;
    stats([&](const Figures& f) { return f.before[i]; }, m, sd);
    stats([&](const Figures& f) { return f.after[i]; }, ma, sda);
    std::printf("| %.1f deg std before / after | %.3f / %.3f | %.4f / %.4f | %.4f +- %.4f / %.4f +- %.4f |\n",
                kFields[i], kPaperBefore[i], kPaperAfter[i], all[0].before[i], all[0].after[i], m, sd, ma,
                sda);
    ok = ok && std::abs(m - kPaperBefore[i]) <= 0.004 && std::abs(ma - kPaperAfter[i]) <= 0.004;
  }
  double m, sd;
  stats([](const Figures& f) { return f.improvement(); }, m, sd);
  std::printf("| centre improvement | 43.8 %% | %.1f %% | %.1f +- %.1f %% |\n", all[0].improvement(), m, sd);
  ok = ok && m >= 35 && m <= 52;
  stats([](const Figures& f) { return f.randomX; }, m, sd);
  double my, sdy;
  stats([](const Figures& f) { return f.randomY; }, my, sdy);
  std::printf("| random error x / y | 0.0036 | %.4f / %.4f | %.4f +- %.4f / %.4f +- %.4f |\n", all[0].randomX,
              all[0].randomY, m, sd, my, sdy);
  ok = ok && m >= 0.0032 && m <= 0.0040 && my >= 0.0032 && my <= 0.0040;
  stats([](const Figures& f) { return f.centreYBefore; }, m, sd);
  stats([](const Figures& f) { return f.centreYAfter; }, my, sdy);
  std::printf("| centre y std before / after (own model) | - | %.4f / %.4f | %.4f +- %.4f / %.4f +- %.4f |\n",
              all[0].centreYBefore, all[0].centreYAfter, m, sd, my, sdy);
  std::printf("%s\n", ok ? "mean within every acceptance band" : "mean OUTSIDE an acceptance band");
  return ok ? 0 : 1;
}
