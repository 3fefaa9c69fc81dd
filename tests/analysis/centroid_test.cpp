#include "analysis/centroid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analysis/pixel_model.h"

namespace sb::analysis {
namespace {

ImageView view3x3(const std::vector<double>& g, int col0 = 10, int row0 = 20) {
  return ImageView{col0, row0, 3, 3, g};
}

TEST(CentreOfGravity, HandComputed3x3Raw) {
  // Columns 10..12, rows 20..22.
  // clang-format off
  const std::vector<double> g{0, 1, 0,
                              2, 4, 1,
                              0, 2, 0};
  // clang-format on
  const Centroid c = centreOfGravity(view3x3(g));
  ASSERT_TRUE(c.usable());
  // Grey sum 10; column sums 2, 7, 1; row sums 1, 7, 2.
  EXPECT_DOUBLE_EQ(c.xPx, (2 * 10.0 + 7 * 11.0 + 1 * 12.0) / 10.0);  // 10.9
  EXPECT_DOUBLE_EQ(c.yPx, (1 * 20.0 + 7 * 21.0 + 2 * 22.0) / 10.0);  // 21.1
  EXPECT_DOUBLE_EQ(c.greySum, 10.0);
  EXPECT_DOUBLE_EQ(c.peak, 4.0);
  EXPECT_EQ(c.pixelCount, 9);
}

TEST(CentreOfGravity, ThresholdExcludesPixelsAndConventionsDiffer) {
  // clang-format off
  const std::vector<double> g{0, 1, 0,
                              2, 4, 1,
                              0, 2, 0};
  // clang-format on
  // Threshold 2: pixels 2 (col 10), 4 (col 11, row 21), 2 (col 11, row 22) take part.
  const Centroid raw = centreOfGravity(view3x3(g), CogOptions{2.0, ThresholdConvention::Raw});
  ASSERT_TRUE(raw.usable());
  EXPECT_EQ(raw.pixelCount, 3);
  EXPECT_DOUBLE_EQ(raw.greySum, 8.0);
  EXPECT_DOUBLE_EQ(raw.xPx, (2 * 10.0 + 6 * 11.0) / 8.0);  // 10.75
  EXPECT_DOUBLE_EQ(raw.yPx, (6 * 21.0 + 2 * 22.0) / 8.0);  // 21.25
  // Subtract: weights 0, 2, 0 -> the centre pixel alone.
  const Centroid sub = centreOfGravity(view3x3(g), CogOptions{2.0, ThresholdConvention::Subtract});
  ASSERT_TRUE(sub.usable());
  EXPECT_EQ(sub.pixelCount, 3);
  EXPECT_DOUBLE_EQ(sub.greySum, 8.0);
  EXPECT_DOUBLE_EQ(sub.xPx, 11.0);
  EXPECT_DOUBLE_EQ(sub.yPx, 21.0);
}

TEST(CentreOfGravity, SquaredWeightsHandComputed) {
  // clang-format off
  const std::vector<double> g{0, 1, 0,
                              2, 4, 1,
                              0, 2, 0};
  // clang-format on
  const Centroid c = squaredWeightedCentroid(view3x3(g));
  ASSERT_TRUE(c.usable());
  // w^2: col 10: 4, col 11: 1+16+4 = 21, col 12: 1; total 26.
  EXPECT_DOUBLE_EQ(c.xPx, (4 * 10.0 + 21 * 11.0 + 1 * 12.0) / 26.0);
  EXPECT_DOUBLE_EQ(c.yPx, (1 * 20.0 + 21 * 21.0 + 4 * 22.0) / 26.0);
  const Centroid s = squaredWeightedCentroid(view3x3(g), CogOptions{1.0, ThresholdConvention::Subtract});
  // (g-1)^2 over g >= 1: col 10: 1, col 11: 0 + 9 + 1 = 10, col 12: 0; total 11.
  EXPECT_DOUBLE_EQ(s.xPx, (1 * 10.0 + 10 * 11.0) / 11.0);
}

TEST(CentreOfGravity, SymmetricSpotIsAtItsCentre) {
  const PixelWindow w = PixelWindow::centred(300, 200, 7);
  std::vector<double> grey(49);
  ASSERT_TRUE(renderSpot(Spot{300.0, 200.0, 0.6, 5000.0}, PixelResponse::full(), w, grey));
  for (auto c : {centreOfGravity(ImageView{w.col0, w.row0, 7, 7, grey}),
                 squaredWeightedCentroid(ImageView{w.col0, w.row0, 7, 7, grey}),
                 centreOfGravity(ImageView{w.col0, w.row0, 7, 7, grey},
                                 CogOptions{50.0, ThresholdConvention::Subtract})}) {
    ASSERT_TRUE(c.usable());
    EXPECT_NEAR(c.xPx, 300.0, 1e-12);
    EXPECT_NEAR(c.yPx, 200.0, 1e-12);
  }
  // Half-pixel position is a symmetry point too.
  std::vector<double> even(64);
  ASSERT_TRUE(
      renderSpot(Spot{300.5, 199.5, 0.6, 5000.0}, PixelResponse::full(), PixelWindow{297, 196, 8, 8}, even));
  const Centroid c = centreOfGravity(ImageView{297, 196, 8, 8, even});
  EXPECT_NEAR(c.xPx, 300.5, 1e-12);
  EXPECT_NEAR(c.yPx, 199.5, 1e-12);
}

TEST(CentreOfGravity, Uint16ViewMatchesDouble) {
  const std::vector<std::uint16_t> g16{0, 1, 0, 2, 4, 1, 0, 2, 0};
  const std::vector<double> g{0, 1, 0, 2, 4, 1, 0, 2, 0};
  const Centroid a = centreOfGravity(ImageViewU16{10, 20, 3, 3, g16}, CogOptions{2.0});
  const Centroid b = centreOfGravity(view3x3(g), CogOptions{2.0});
  EXPECT_EQ(a.xPx, b.xPx);
  EXPECT_EQ(a.yPx, b.yPx);
  EXPECT_EQ(a.pixelCount, b.pixelCount);
  const Centroid s = squaredWeightedCentroid(ImageViewU16{10, 20, 3, 3, g16});
  EXPECT_TRUE(s.usable());
}

TEST(CentreOfGravity, FailuresAreStatusesNotNaN) {
  const std::vector<double> zeros(9, 0.0);
  Centroid c = centreOfGravity(view3x3(zeros), CogOptions{1.0});
  EXPECT_EQ(c.status, CentroidStatus::NoPixelAboveThreshold);
  EXPECT_FALSE(c.usable());
  c = centreOfGravity(view3x3(zeros));
  EXPECT_EQ(c.status, CentroidStatus::ZeroWeight);
  const std::vector<double> flat(9, 2.0);
  c = centreOfGravity(view3x3(flat), CogOptions{2.0, ThresholdConvention::Subtract});
  EXPECT_EQ(c.status, CentroidStatus::ZeroWeight);
  std::vector<double> withNan{0, 1, 0, 2, std::nan(""), 1, 0, 2, 0};
  EXPECT_EQ(centreOfGravity(view3x3(withNan)).status, CentroidStatus::NonFiniteInput);
  std::vector<double> withInf{0, 1, 0, 2, HUGE_VAL, 1, 0, 2, 0};
  EXPECT_EQ(squaredWeightedCentroid(view3x3(withInf)).status, CentroidStatus::NonFiniteInput);
  EXPECT_EQ(centreOfGravity(view3x3(flat), CogOptions{std::nan("")}).status, CentroidStatus::NonFiniteInput);
  const std::vector<double> four(4, 1.0);
  EXPECT_EQ(centreOfGravity(ImageView{0, 0, 3, 3, four}).status, CentroidStatus::InvalidView);
  EXPECT_EQ(centreOfGravity(ImageView{0, 0, 0, 0, {}}).status, CentroidStatus::InvalidView);
  // Huge grey levels whose squares overflow are refused, not turned into NaN.
  const std::vector<double> huge(9, 1e300);
  c = squaredWeightedCentroid(view3x3(huge));
  EXPECT_FALSE(c.usable());
  EXPECT_TRUE(std::isfinite(c.xPx));
  for (auto s :
       {CentroidStatus::Ok, CentroidStatus::InvalidView, CentroidStatus::NonFiniteInput,
        CentroidStatus::NoPixelAboveThreshold, CentroidStatus::ZeroWeight, CentroidStatus::FitDidNotConverge,
        CentroidStatus::FitDegenerate, CentroidStatus::OutsideWindow})
    EXPECT_FALSE(describe(s).empty());
}

// A point-sampled Gaussian built from known parameters: the fit must give them back.
std::vector<double> sampledGaussian(int side, double a, double xc, double yc, double s, double b) {
  std::vector<double> g(static_cast<std::size_t>(side * side));
  for (int r = 0; r < side; ++r)
    for (int c = 0; c < side; ++c)
      g[r * side + c] = a * std::exp(-((c - xc) * (c - xc) + (r - yc) * (r - yc)) / (2 * s * s)) + b;
  return g;
}

TEST(GaussianFit, RecoversKnownParameters) {
  const auto g = sampledGaussian(7, 120.0, 3.23, 2.81, 0.9, 4.0);
  const GaussFit f = gaussianFit(ImageView{100, 50, 7, 7, g});
  ASSERT_TRUE(f.usable()) << describe(f.status);
  EXPECT_NEAR(f.xPx, 103.23, 1e-8);
  EXPECT_NEAR(f.yPx, 52.81, 1e-8);
  EXPECT_NEAR(f.amplitude, 120.0, 1e-6);
  EXPECT_NEAR(f.sigmaPx, 0.9, 1e-8);
  EXPECT_NEAR(f.background, 4.0, 1e-6);
  EXPECT_GT(f.iterations, 0);
}

TEST(GaussianFit, SymmetricIntegratedSpotIsAtItsCentre) {
  const PixelWindow w = PixelWindow::centred(5, 5, 5);
  std::vector<double> grey(25);
  ASSERT_TRUE(renderSpot(Spot{5.0, 5.0, 0.5, 1000.0}, PixelResponse::full(), w, grey));
  const GaussFit f = gaussianFit(ImageView{w.col0, w.row0, 5, 5, grey});
  ASSERT_TRUE(f.usable());
  EXPECT_NEAR(f.xPx, 5.0, 1e-9);
  EXPECT_NEAR(f.yPx, 5.0, 1e-9);
}

TEST(GaussianFit, RefusesDegenerateInput) {
  const std::vector<double> flat(25, 3.0);
  EXPECT_EQ(gaussianFit(ImageView{0, 0, 5, 5, flat}).status, CentroidStatus::FitDegenerate);
  const std::vector<double> few{1, 2, 1, 2};
  EXPECT_EQ(gaussianFit(ImageView{0, 0, 2, 2, few}).status, CentroidStatus::FitDegenerate);
  std::vector<double> nan(25, 1.0);
  nan[3] = std::nan("");
  EXPECT_EQ(gaussianFit(ImageView{0, 0, 5, 5, nan}).status, CentroidStatus::NonFiniteInput);
  const auto g = sampledGaussian(7, 120.0, 3.23, 2.81, 0.9, 4.0);
  const GaussFit once = gaussianFit(ImageView{0, 0, 7, 7, g}, GaussFitOptions{1, 1e-10});
  EXPECT_EQ(once.status, CentroidStatus::FitDidNotConverge);
  EXPECT_EQ(once.xPx, 0.0);
}

}  // namespace
}  // namespace sb::analysis
