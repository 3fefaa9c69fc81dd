// End-to-end: `starbench model crlb` prints the random-error bound for given photometry.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "bench/program_test_support.h"

namespace sb::testing {
namespace {

class ModelCrlbTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (programPath().empty()) GTEST_FAIL() << "STARBENCH_EXE must be set (ctest sets it)";
  }
  Workdir dir_;
};

TEST_F(ModelCrlbTest, WellSampledBoundIsTheClosedForm) {
  auto r = runProgram(dir_, {"model", "crlb", "--signal", "1e5", "--sigma", "2", "--window", "21",
                             "--phase-steps", "2", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const double closed = std::sqrt(4.0 + 1.0 / 12.0) / std::sqrt(1e5);
  EXPECT_NEAR(j["crlb_x_px"].get<double>() / closed, 1.0, 1e-4);
  EXPECT_NEAR(j["crlb_y_px"].get<double>() / closed, 1.0, 1e-4);
  EXPECT_EQ(j["positions"].get<int>(), 4);
}

TEST_F(ModelCrlbTest, GreyLevelsWithAGainAreElectrons) {
  auto grey = runProgram(dir_, {"model", "crlb", "--signal", "400", "--gain", "2.47", "--json"});
  auto electrons = runProgram(dir_, {"model", "crlb", "--signal", "988", "--json"});
  ASSERT_EQ(grey.exitCode, 0) << grey.err;
  ASSERT_EQ(electrons.exitCode, 0) << electrons.err;
  EXPECT_NEAR(nlohmann::json::parse(grey.out)["crlb_x_px"].get<double>(),
              nlohmann::json::parse(electrons.out)["crlb_x_px"].get<double>(), 1e-12);
  auto text = runProgram(dir_, {"model", "crlb", "--signal", "988"});
  ASSERT_EQ(text.exitCode, 0);
  EXPECT_NE(text.out.find("x: 0.0"), std::string::npos) << text.out;
}

TEST_F(ModelCrlbTest, BadUsageExitsTwoWithAMessage) {
  auto r = runProgram(dir_, {"model", "crlb", "--signal", "100", "--window", "4"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("window side 4"), std::string::npos) << r.err;
  EXPECT_EQ(runProgram(dir_, {"model", "crlb"}).exitCode, 2);  // --signal is required
  EXPECT_EQ(runProgram(dir_, {"model", "crlb", "--signal", "100", "--gain", "0"}).exitCode, 2);
  EXPECT_EQ(runProgram(dir_, {"model", "crlb", "--signal", "-5"}).exitCode, 2);
}

}  // namespace
}  // namespace sb::testing
