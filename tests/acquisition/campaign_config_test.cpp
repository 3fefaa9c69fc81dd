#include "acquisition/campaign_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "acquisition/plan.h"
#include "config_test_support.h"

namespace sb::acq {
namespace {

using ::testing::HasSubstr;

const char* const kCampaignFiles[] = {
    "scurve-center-x.toml",  "scurve-center-y.toml", "scurve-field.toml", "random-error.toml",
    "calibration-grid.toml", "paper.toml",           "scurve-2d.toml",    "scurve-center-x-adaptive.toml"};
const char* const kBenchFiles[] = {"sim.toml", "fast.toml", "lab.toml", "fast-ringing.toml"};

TEST(CampaignConfig, EveryCommittedCampaignParsesAndExpandsOnEveryCommittedBench) {
  for (const char* benchFile : kBenchFiles) {
    const auto bench = loadBenchConfig(testing::configsDir() / "benches" / benchFile);
    ASSERT_TRUE(bench) << bench.error().describe();
    for (const char* file : kCampaignFiles) {
      const auto campaign = loadCampaignConfig(testing::configsDir() / "campaigns" / file, *bench);
      ASSERT_TRUE(campaign) << file << " on " << benchFile << ": " << campaign.error().describe();
      EXPECT_FALSE(campaign->name.empty()) << file;
      EXPECT_FALSE(campaign->procedures.empty()) << file;
      const auto plan = expandPlan(*campaign, *bench);
      ASSERT_TRUE(plan) << file << ": " << plan.error().describe();
      EXPECT_GT(plan->measurementCount(), 0) << file;
    }
  }
}

TEST(CampaignConfig, ThereIsNoUntestedCampaignFile) {
  std::size_t count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(testing::configsDir() / "campaigns")) {
    if (entry.path().extension() == ".toml") ++count;
  }
  EXPECT_EQ(count, std::size(kCampaignFiles));
}

TEST(CampaignConfig, ScurveCenterXIsThePapersScan) {
  const auto c =
      loadCampaignConfig(testing::configsDir() / "campaigns" / "scurve-center-x.toml", defaultBenchConfig());
  ASSERT_TRUE(c) << c.error().describe();
  ASSERT_EQ(c->procedures.size(), 1u);
  const Procedure& p = c->procedures[0];
  ASSERT_TRUE(std::holds_alternative<SCurveScan>(p.spec));
  EXPECT_EQ(p.kind(), "scurve");
  EXPECT_EQ(p.analysis(), "scurve");
  const auto& scan = std::get<SCurveScan>(p.spec);
  EXPECT_EQ(scan.axis, devices::Axis::Outer);
  EXPECT_EQ(scan.stepDeg, 0.0004);
  EXPECT_EQ(scan.count, 150);
  EXPECT_EQ(p.samples, 20);
  EXPECT_EQ(p.approach, Approach::Positive);
  EXPECT_EQ(c->starMagnitude, 4.0);
  EXPECT_EQ(c->band, (devices::SpectralBand{560, 820}));
}

TEST(CampaignConfig, MinimalScurveTakesTheDocumentedDefaults) {
  const auto c = parseCampaignConfig(R"(
[campaign]
name = "m"
[sampling]
samples = 7
[[procedure]]
type = "scurve"
axis = "inner"
)",
                                     "m.toml", defaultBenchConfig());
  ASSERT_TRUE(c) << c.error().describe();
  const Procedure& p = c->procedures[0];
  EXPECT_EQ(p.name, "scurve-1");
  EXPECT_EQ(p.samples, 7);  // from [sampling]
  ASSERT_TRUE(std::holds_alternative<SCurveScan>(p.spec));
  const auto& scan = std::get<SCurveScan>(p.spec);
  EXPECT_EQ(scan.axis, devices::Axis::Inner);
  EXPECT_EQ(scan.startDeg, 0.0);
  EXPECT_EQ(scan.stepDeg, 0.0004);
  EXPECT_EQ(scan.count, 150);
  EXPECT_EQ(p.approach, Approach::Positive);
  EXPECT_EQ(p.overshootDeg, 0.01);
  EXPECT_EQ(c->finalLamp, FinalLamp::Off);
  EXPECT_FALSE(c->reference.has_value());
  EXPECT_TRUE(c->settling.discardEarlyExposures);
}

struct BadCampaign {
  const char* name;
  const char* text;
  std::vector<std::string> expected;
};

class BadCampaignFile : public ::testing::TestWithParam<BadCampaign> {};

// Line 1 "[campaign]", line 2 the name; procedures start at line 3.
#define HEAD "[campaign]\nname = \"t\"\n"

TEST_P(BadCampaignFile, IsRefusedWithFileLineAndKey) {
  const BadCampaign& bad = GetParam();
  BenchConfig bench = defaultBenchConfig();
  bench.turntable.outer.limits.maxDeg = 7.0;  // as a bench file may narrow it
  const auto cfg = parseCampaignConfig(bad.text, "campaign.toml", bench);
  ASSERT_FALSE(cfg) << bad.name;
  EXPECT_EQ(cfg.error().code, Errc::Config);
  for (const auto& want : bad.expected) EXPECT_THAT(cfg.error().message, HasSubstr(want)) << bad.name;
}

const BadCampaign kBadCampaigns[] = {
    {"step below the resolution",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\n[[procedure]]\ntype = \"scurve\"\naxis = "
          "\"outer\"\nstep_deg = 0.000001\n",
     {"campaign.toml:9: procedure[2].step_deg = 0.000001 is below the turntable resolution 0.00001 deg"}},
    {"step not a multiple of the resolution",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\nstep_deg = 0.000015\n",
     {"campaign.toml:6: procedure[1].step_deg = 0.000015 is not a multiple of the turntable resolution "
      "0.00001 deg"}},
    {"zero samples",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\nsamples = 0\n",
     {"campaign.toml:6: procedure[1].samples = 0 is outside 1 .. 100000"}},
    {"zero default samples",
     HEAD "[sampling]\nsamples = 0\n[[procedure]]\ntype = \"grid\"\nouter_min_deg = 0\nouter_max_deg = "
          "0\ninner_min_deg = 0\ninner_max_deg = 0\n",
     {"campaign.toml:4: sampling.samples = 0 is outside 1 .. 100000"}},
    {"start outside the inner limits",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"inner\"\nstart_deg = 95\n",
     {"campaign.toml:6: procedure[1].start_deg = 95 is outside the inner axis limits -90 .. 90 deg"}},
    {"last position outside the bench file's limits",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\nstart_deg = 6.99\ncount = 150\n",
     {"campaign.toml:7: procedure[1].count = 150 puts the last position (number 150) at 7.0496 deg, outside "
      "the outer axis limits -180 .. 7 deg"}},
    {"approach point outside the limits",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"inner\"\nstart_deg = -90\nstep_deg = 0.001\ncount = "
          "10\novershoot_deg = 0.5\n",
     {"campaign.toml:9: procedure[1].overshoot_deg = 0.5 puts the approach point at -90.5 deg, outside the "
      "inner axis limits"}},
    {"hold angle outside",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"inner\"\nhold_deg = 8\n",
     {"campaign.toml:6: procedure[1].hold_deg = 8 is outside the outer axis limits -180 .. 7 deg"}},
    {"last position of a default-length scan",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\nstart_deg = 6.99\n",
     {"campaign.toml:6: procedure[1].start_deg = 6.99 puts the last position (number 150) at 7.0496 deg"}},
    {"field point outside",
     HEAD "[[procedure]]\ntype = \"scurve_field\"\nfield_outer_deg = [0, 0.5, 2, 4, 6, 8]\n",
     {"campaign.toml:5: procedure[1].field_outer_deg = [0, 0.5, 2, 4, 6, 8] puts field point 6 (8 deg) at 8 "
      "deg, outside the outer axis limits -180 .. 7 deg"}},
    {"field list of strings",
     HEAD "[[procedure]]\ntype = \"scurve_field\"\nfield_outer_deg = [\"a\"]\n",
     {"campaign.toml:5: procedure[1].field_outer_deg = [\"a\"] must hold numbers only"}},
    {"field list missing",
     HEAD "[[procedure]]\ntype = \"scurve_field\"\n",
     {"campaign.toml:3: procedure[1].field_outer_deg is required in [procedure[1]]"}},
    {"typo in a procedure key",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\nstpe_deg = 0.0004\n",
     {"campaign.toml:6: unknown key procedure[1].stpe_deg (allowed here:", "step_deg"}},
    {"key of another procedure type",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\nseed = 3\n",
     {"campaign.toml:6: unknown key procedure[1].seed"}},
    {"unknown type",
     HEAD "[[procedure]]\ntype = \"spiral\"\n",
     {"campaign.toml:4: procedure[1].type = \"spiral\" is not one of \"scurve\", \"scurve_field\", "
      "\"scurve_2d\", "
      "\"random_positions\", \"grid\""}},
    {"missing type",
     HEAD "[[procedure]]\naxis = \"outer\"\n",
     {"campaign.toml:3: procedure[1].type is required"}},
    {"missing axis",
     HEAD "[[procedure]]\ntype = \"scurve\"\n",
     {"campaign.toml:3: procedure[1].axis is required"}},
    {"unknown axis",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"x\"\n",
     {"campaign.toml:5: procedure[1].axis = \"x\" is not one of \"outer\", \"inner\""}},
    {"count as a string",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\ncount = \"150\"\n",
     {"campaign.toml:6: procedure[1].count = \"150\" must be an integer"}},
    {"count as a float",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\ncount = 150.0\n",
     {"campaign.toml:6: procedure[1].count = 150.0 must be an integer"}},
    {"one-position S-curve",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\ncount = 1\n",
     {"campaign.toml:6: procedure[1].count = 1 is outside 2 .. 100000 positions"}},
    {"unknown approach",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\napproach = \"sideways\"\n",
     {"campaign.toml:6: procedure[1].approach = \"sideways\" is not one of \"direct\", \"positive\", "
      "\"negative\""}},
    {"overshoot without approach",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\napproach = \"direct\"\novershoot_deg = 0.1\n",
     {"campaign.toml:7: procedure[1].overshoot_deg = 0.1 needs approach"}},
    {"missing campaign name",
     "[campaign]\noperator = \"x\"\n[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:1: campaign.name is required in [campaign]"}},
    {"missing campaign table",
     "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:1: campaign is required in the file"}},
    {"no procedure", HEAD, {"campaign.toml:1: procedure is required in the file"}},
    {"unknown top-level table",
     HEAD "[campain]\nx = 1\n[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:3: unknown key campain"}},
    {"magnitude out of range",
     HEAD "[star]\nmagnitude = 9\n[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:4: star.magnitude = 9 is outside -1 .. 8 mv"}},
    {"band inverted",
     HEAD "[star]\nband_nm = [820, 560]\n[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:4: star.band_nm = [820, 560] must lie inside 400 .. 1000 nm with lo < hi"}},
    {"grid step does not divide",
     HEAD "[[procedure]]\ntype = \"grid\"\nouter_min_deg = -6\nouter_max_deg = 6\nouter_step_deg = "
          "5\ninner_min_deg = -8\ninner_max_deg = 8\n",
     {"campaign.toml:7: procedure[1].outer_step_deg = 5 does not divide the outer range -6 .. 6 deg into "
      "whole steps"}},
    {"grid without bounds",
     HEAD "[[procedure]]\ntype = \"grid\"\nouter_min_deg = -6\nouter_max_deg = 6\n",
     {"campaign.toml:3: procedure[1].inner_min_deg is required",
      "campaign.toml:3: procedure[1].inner_max_deg is required"}},
    {"random rectangle empty",
     HEAD "[[procedure]]\ntype = \"random_positions\"\nseed = 1\nouter_min_deg = 1\nouter_max_deg = "
          "1\ninner_min_deg = -1\ninner_max_deg = 1\n",
     {"campaign.toml:7: procedure[1].outer_max_deg = 1 must be > outer_min_deg = 1"}},
    {"random without seed",
     HEAD "[[procedure]]\ntype = \"random_positions\"\nouter_min_deg = -1\nouter_max_deg = 1\ninner_min_deg "
          "= -1\ninner_max_deg = 1\n",
     {"campaign.toml:3: procedure[1].seed is required"}},
    {"random rectangle outside the limits",
     HEAD "[[procedure]]\ntype = \"random_positions\"\nseed = 1\nouter_min_deg = -1\nouter_max_deg = "
          "9\ninner_min_deg = -1\ninner_max_deg = 1\n",
     {"campaign.toml:7: procedure[1].outer_max_deg = 9 is outside the outer axis limits -180 .. 7 deg"}},
    {"more samples than frames",
     HEAD "[sampling]\nmax_frames_per_position = 10\n[[procedure]]\ntype = \"scurve\"\naxis = "
          "\"outer\"\nsamples = 20\n",
     {"campaign.toml:8: procedure[1].samples = 20 needs 20 samples per position but "
      "sampling.max_frames_per_position is 10"}},
    {"duplicate procedure names",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\nname = \"a\"\n[[procedure]]\ntype = "
          "\"scurve\"\naxis = \"inner\"\nname = \"a\"\n",
     {"campaign.toml:7: procedure[2].name \"a\" is already used by procedure[1]"}},
    {"reference without interval",
     HEAD "[reference]\nouter_deg = 0\n[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:3: reference.every_positions is required in [reference]"}},
    {"reference outside",
     HEAD "[reference]\nouter_deg = 0\ninner_deg = 91\nevery_positions = 10\n[[procedure]]\ntype = "
          "\"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:5: reference.inner_deg = 91 is outside the inner axis limits -90 .. 90 deg"}},
    {"reference approach point outside",
     HEAD "[reference]\nouter_deg = 0\ninner_deg = -90\nevery_positions = 10\n[[procedure]]\ntype = "
          "\"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:5: reference.inner_deg = -90 puts the reference's approach point at -90.01 deg, outside "
      "the inner axis limits"}},
    {"unknown final lamp",
     HEAD "[finish]\nlamp = \"dim\"\n[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:4: finish.lamp = \"dim\" is not one of \"off\", \"on\", \"unchanged\""}},
    {"wrong type of a setting",
     HEAD "[settling]\nwait_star_stable = \"yes\"\n[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\n",
     {"campaign.toml:4: settling.wait_star_stable = \"yes\" must be true or false"}},
    {"procedure as a table",
     HEAD "[procedure]\ntype = \"scurve\"\n",
     {"campaign.toml:3: [procedure] must be an array"}},
    {"every issue is reported",
     HEAD "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\nsamples = 0\nstep_deg = "
          "0\n[[procedure]]\ntype = \"grid\"\nouter_min_deg = -8\n",
     {"campaign.toml:6: procedure[1].samples = 0",
      "campaign.toml:7: procedure[1].step_deg = 0 must be > 0 deg",
      "campaign.toml:8: procedure[2].outer_max_deg is required"}},
};

#undef HEAD

INSTANTIATE_TEST_SUITE_P(Table, BadCampaignFile, ::testing::ValuesIn(kBadCampaigns));

}  // namespace
}  // namespace sb::acq
