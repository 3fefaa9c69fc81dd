// The bench file's `driver` and `trace` keys: defaults for a file without them, names the driver
// registry knows, and an unknown name refused with the key, the file and the names there are.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "acquisition/bench_config.h"
#include "devices/skeleton_turntable_driver.h"

namespace sb::acq {
namespace {

using ::testing::HasSubstr;

TEST(BenchDriverConfig, AFileWithoutTheKeysGetsTheIcdDriverAndNoTrace) {
  const auto cfg = parseBenchConfig("[turntable]\nkind = \"sim\"\n", "old.toml");
  ASSERT_TRUE(cfg) << cfg.error().message;
  EXPECT_EQ(cfg->turntable.driver, "icd-ascii");
  EXPECT_EQ(cfg->starSimulator.driver, "icd-ascii");
  EXPECT_FALSE(cfg->turntable.link.trace);
  EXPECT_FALSE(cfg->sensor.link.trace);
}

TEST(BenchDriverConfig, ReadsADriverOfTheRegistryAndTracePerInstrument) {
  const auto cfg = parseBenchConfig(R"([turntable]
kind = "tcp"
host = "10.0.0.7"
driver = "skeleton"
trace = true

[star_simulator]
kind = "sim"
driver = "icd-ascii"

[sensor]
kind = "sim"
trace = true
)",
                                    "lab.toml");
  ASSERT_TRUE(cfg) << cfg.error().message;
  EXPECT_EQ(cfg->turntable.driver, devices::kSkeletonTurntableDriver);
  EXPECT_TRUE(cfg->turntable.link.trace);
  EXPECT_FALSE(cfg->starSimulator.link.trace);
  EXPECT_TRUE(cfg->sensor.link.trace);
}

TEST(BenchDriverConfig, AnUnknownDriverNamesTheKeyTheFileAndTheKnownNames) {
  const auto cfg = parseBenchConfig(
      "[turntable]\nkind = \"tcp\"\nhost = \"h\"\ndriver = \"acme-9000\"\n\n"
      "[star_simulator]\nkind = \"sim\"\ndriver = \"skeleton\"\n",
      "typo.toml");
  ASSERT_FALSE(cfg);
  EXPECT_EQ(cfg.error().code, Errc::Config);
  EXPECT_THAT(
      cfg.error().message,
      HasSubstr("typo.toml:4: turntable.driver = \"acme-9000\" is not a turntable driver of this build "
                "(known: \"icd-ascii\", \"skeleton\")"));
  EXPECT_THAT(cfg.error().message,
              HasSubstr("typo.toml:8: star_simulator.driver = \"skeleton\" is not a star simulator driver of "
                        "this build (known: \"icd-ascii\")"));
}

TEST(BenchDriverConfig, ASimulatedInstrumentTakesTheIcdDriverOnly) {
  const auto cfg = parseBenchConfig("[turntable]\nkind = \"sim\"\ndriver = \"skeleton\"\n", "sim.toml");
  ASSERT_FALSE(cfg);
  EXPECT_THAT(cfg.error().message, HasSubstr("sim.toml:3: turntable.driver = \"skeleton\" cannot drive the "
                                             "simulated turntable: it speaks \"icd-ascii\" only"));
}

TEST(BenchDriverConfig, TraceMustBeABoolean) {
  const auto cfg = parseBenchConfig("[sensor]\nkind = \"sim\"\ntrace = \"yes\"\n", "t.toml");
  ASSERT_FALSE(cfg);
  EXPECT_THAT(cfg.error().message, HasSubstr("t.toml:3: sensor.trace"));
}

}  // namespace
}  // namespace sb::acq
