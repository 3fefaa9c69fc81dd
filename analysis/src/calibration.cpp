#include "analysis/calibration.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <unsupported/Eigen/LevenbergMarquardt>

namespace sb::analysis {

namespace {

constexpr std::array<std::string_view, kCalibParamCount> kNames{"focal_length_px",
                                                                "principal_x_px",
                                                                "principal_y_px",
                                                                "k1",
                                                                "k2",
                                                                "mount_x_deg",
                                                                "mount_y_deg",
                                                                "mount_z_deg",
                                                                "collimator_azimuth_deg",
                                                                "collimator_elevation_deg"};

// Central-difference steps. The image is linear in f, the principal point and k1, k2, so their
// steps only need to stay clear of rounding; the angles' step keeps the truncation error
// (f h^2 / 6 per deg) far below 1e-9 px.
constexpr std::array<double, kCalibParamCount> kSteps{1e-2, 1e-2, 1e-2, 1e-6, 1e-6,
                                                      1e-5, 1e-5, 1e-5, 1e-5, 1e-5};

std::size_t index(CalibParam p) {
  return static_cast<std::size_t>(p);
}

std::string str(double v) {
  return std::to_string(v);
}

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// The present records with their weights (sqrt of count / std^2, or 1), the fitted problem.
struct Problem {
  std::vector<const GridRecord*> points;
  std::vector<double> sqrtWx, sqrtWy;
  std::vector<CalibParam> free;
  BenchGeometryParams nominal;

  BenchGeometryParams paramsAt(const Eigen::VectorXd& dev) const {
    BenchGeometryParams g = nominal;
    for (std::size_t j = 0; j < free.size(); ++j)
      setCalibParam(g, free[j], calibParamValue(nominal, free[j]) + dev[static_cast<Eigen::Index>(j)]);
    return g;
  }

  // Weighted residuals model - measured; fails where the parameters leave the geometry's valid
  // range or a position leaves the field.
  Status residuals(const Eigen::VectorXd& dev, Eigen::VectorXd& out) const {
    auto geometry = BenchGeometry::create(paramsAt(dev));
    if (!geometry) return tl::unexpected(geometry.error());
    for (std::size_t i = 0; i < points.size(); ++i) {
      auto p = geometry->imagePoint(points[i]->outerDeg, points[i]->innerDeg);
      if (!p) return tl::unexpected(p.error());
      const auto r = static_cast<Eigen::Index>(2 * i);
      out[r] = (p->xPx - points[i]->xPx) * sqrtWx[i];
      out[r + 1] = (p->yPx - points[i]->yPx) * sqrtWy[i];
    }
    return {};
  }

  Status jacobian(const Eigen::VectorXd& dev, Eigen::MatrixXd& jac) const {
    Eigen::VectorXd plus(jac.rows()), minus(jac.rows());
    for (std::size_t j = 0; j < free.size(); ++j) {
      const auto c = static_cast<Eigen::Index>(j);
      const double h = kSteps[index(free[j])];
      Eigen::VectorXd d = dev;
      d[c] = dev[c] + h;
      if (auto s = residuals(d, plus); !s) return s;
      d[c] = dev[c] - h;
      if (auto s = residuals(d, minus); !s) return s;
      jac.col(c) = (plus - minus) / (2.0 * h);
    }
    return {};
  }
};

struct Functor : Eigen::DenseFunctor<double> {
  const Problem& problem;
  std::string* failure;
  Functor(const Problem& p, int inputs, int values, std::string* why)
      : Eigen::DenseFunctor<double>(inputs, values), problem(p), failure(why) {}
  int operator()(const InputType& x, ValueType& fvec) const {
    if (auto s = problem.residuals(x, fvec); !s) {
      *failure = s.error().message;
      return -1;
    }
    return 0;
  }
  int df(const InputType& x, JacobianType& fjac) const {
    if (auto s = problem.jacobian(x, fjac); !s) {
      *failure = s.error().message;
      return -1;
    }
    return 0;
  }
};

// Singular values and right singular vectors of the column-normalised Jacobian.
struct Conditioning {
  Eigen::VectorXd colNorms;
  Eigen::VectorXd singular;
  Eigen::MatrixXd v;
  double ratio = 0.0;  // smallest / largest
};

Conditioning condition(const Eigen::MatrixXd& jac) {
  Conditioning c;
  c.colNorms = jac.colwise().norm().transpose();
  Eigen::MatrixXd n = jac;
  for (Eigen::Index j = 0; j < n.cols(); ++j)
    if (c.colNorms[j] > 0.0) n.col(j) /= c.colNorms[j];
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(n, Eigen::ComputeThinV);
  c.singular = svd.singularValues();
  c.v = svd.matrixV();
  const double largest = c.singular.size() > 0 ? c.singular[0] : 0.0;
  c.ratio = largest > 0.0 ? c.singular[c.singular.size() - 1] / largest : 0.0;
  return c;
}

// "k1 (+0.71), mount_x_deg (-0.70)": the parameters that make up the weakest direction.
std::string weakestCombination(const Conditioning& c, const std::vector<CalibParam>& free) {
  std::string out;
  const Eigen::Index last = c.singular.size() - 1;
  for (std::size_t j = 0; j < free.size(); ++j) {
    const double w = c.v(static_cast<Eigen::Index>(j), last);
    if (std::abs(w) < 0.2) continue;
    if (!out.empty()) out += ", ";
    char buf[32];
    std::snprintf(buf, sizeof buf, " (%+.2f)", w);
    out += std::string(kNames[index(free[j])]) + buf;
  }
  return out;
}

Status checkRecord(const GridRecord& r, std::size_t i, bool weighted) {
  const std::string where = "calibrate: grid record " + std::to_string(i);
  if (!std::isfinite(r.outerDeg) || !std::isfinite(r.innerDeg))
    return fail(Errc::InvalidArgument, where + ": commanded angles are not finite");
  if (r.count == 0) return {};
  if (!std::isfinite(r.xPx) || !std::isfinite(r.yPx))
    return fail(Errc::InvalidArgument,
                where + ": centroid (" + str(r.xPx) + ", " + str(r.yPx) + ") is not finite");
  if (!std::isfinite(r.stdXPx) || !std::isfinite(r.stdYPx) || r.stdXPx < 0.0 || r.stdYPx < 0.0)
    return fail(Errc::InvalidArgument,
                where + ": std (" + str(r.stdXPx) + ", " + str(r.stdYPx) + ") px must be finite and >= 0");
  if (weighted && (r.stdXPx <= 0.0 || r.stdYPx <= 0.0))
    return fail(Errc::InvalidArgument, where + ": a weighted fit needs std > 0 on both axes");
  return {};
}

}  // namespace

std::string_view calibParamName(CalibParam p) {
  return kNames[index(p)];
}

double calibParamValue(const BenchGeometryParams& g, CalibParam p) {
  switch (p) {
    case CalibParam::FocalLength:
      return g.focalPx;
    case CalibParam::PrincipalX:
      return g.principalXPx;
    case CalibParam::PrincipalY:
      return g.principalYPx;
    case CalibParam::K1:
      return g.distortion.k1;
    case CalibParam::K2:
      return g.distortion.k2;
    case CalibParam::MountX:
      return g.mountXDeg;
    case CalibParam::MountY:
      return g.mountYDeg;
    case CalibParam::MountZ:
      return g.mountZDeg;
    case CalibParam::CollimatorAzimuth:
      return g.collimatorAzimuthDeg;
    case CalibParam::CollimatorElevation:
      return g.collimatorElevationDeg;
  }
  return 0.0;
}

void setCalibParam(BenchGeometryParams& g, CalibParam p, double value) {
  switch (p) {
    case CalibParam::FocalLength:
      g.focalPx = value;
      return;
    case CalibParam::PrincipalX:
      g.principalXPx = value;
      return;
    case CalibParam::PrincipalY:
      g.principalYPx = value;
      return;
    case CalibParam::K1:
      g.distortion.k1 = value;
      return;
    case CalibParam::K2:
      g.distortion.k2 = value;
      return;
    case CalibParam::MountX:
      g.mountXDeg = value;
      return;
    case CalibParam::MountY:
      g.mountYDeg = value;
      return;
    case CalibParam::MountZ:
      g.mountZDeg = value;
      return;
    case CalibParam::CollimatorAzimuth:
      g.collimatorAzimuthDeg = value;
      return;
    case CalibParam::CollimatorElevation:
      g.collimatorElevationDeg = value;
      return;
  }
}

Status CalibrationOptions::validate() const {
  if (auto g = BenchGeometry::create(nominal); !g)
    return fail(Errc::InvalidArgument, "calibrate: nominal geometry: " + g.error().message);
  if (freeParams().empty()) return fail(Errc::InvalidArgument, "calibrate: no parameter is free");
  if (minPositions < 3)
    return fail(Errc::InvalidArgument,
                "calibrate: minPositions " + std::to_string(minPositions) + " must be at least 3");
  if (maxFunctionEvaluations < 10)
    return fail(Errc::InvalidArgument, "calibrate: maxFunctionEvaluations must be at least 10");
  if (!(degeneracyThreshold > 0.0 && degeneracyThreshold < 1.0))
    return fail(Errc::InvalidArgument, "calibrate: degeneracyThreshold must be inside (0, 1)");
  return {};
}

std::vector<CalibParam> CalibrationOptions::freeParams() const {
  std::array<bool, kCalibParamCount> mask{};
  const auto set = [&](CalibParam p) { mask[index(p)] = true; };
  switch (parametrisation) {
    case Parametrisation::Full:
      mask.fill(true);
      mask[index(CalibParam::K2)] = fitK2;
      break;
    case Parametrisation::PrincipalPointAndRoll:
      for (auto p : {CalibParam::FocalLength, CalibParam::PrincipalX, CalibParam::PrincipalY, CalibParam::K1,
                     CalibParam::MountZ})
        set(p);
      if (fitK2) set(CalibParam::K2);
      break;
    case Parametrisation::TiltsAndRoll:
      for (auto p : {CalibParam::FocalLength, CalibParam::K1, CalibParam::MountX, CalibParam::MountY,
                     CalibParam::MountZ})
        set(p);
      if (fitK2) set(CalibParam::K2);
      break;
    case Parametrisation::Custom:
      mask = freeMask;
      break;
  }
  std::vector<CalibParam> out;
  for (std::size_t i = 0; i < kCalibParamCount; ++i)
    if (mask[i]) out.push_back(static_cast<CalibParam>(i));
  return out;
}

std::optional<double> CalibrationResult::correlationOf(CalibParam a, CalibParam b) const {
  const auto ia = std::find(fitted.begin(), fitted.end(), a);
  const auto ib = std::find(fitted.begin(), fitted.end(), b);
  if (ia == fitted.end() || ib == fitted.end() ||
      correlation.rows() != static_cast<Eigen::Index>(fitted.size()))
    return std::nullopt;
  return correlation(ia - fitted.begin(), ib - fitted.begin());
}

Result<CalibrationResult> calibrate(std::span<const GridRecord> records, const CalibrationOptions& options) {
  if (auto s = options.validate(); !s) return tl::unexpected(s.error());
  CalibrationResult out;
  out.params = options.nominal;
  out.residuals.assign(records.size(), CalibrationResidual{});
  Problem problem;
  problem.nominal = options.nominal;
  problem.free = options.freeParams();
  out.fitted = problem.free;
  for (std::size_t i = 0; i < kCalibParamCount; ++i) {
    const auto p = static_cast<CalibParam>(i);
    if (std::find(problem.free.begin(), problem.free.end(), p) == problem.free.end()) out.held.push_back(p);
  }

  std::string missing;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const GridRecord& r = records[i];
    if (auto s = checkRecord(r, i, options.weighted); !s) return tl::unexpected(s.error());
    if (r.count == 0) {
      out.residuals[i].present = false;
      ++out.positionsMissing;
      if (missing.size() < 200)
        missing += (missing.empty() ? "" : ", ") + std::to_string(i) + " (outer " + str(r.outerDeg) +
                   ", inner " + str(r.innerDeg) + ")";
      continue;
    }
    problem.points.push_back(&r);
    const double n = static_cast<double>(r.count);
    problem.sqrtWx.push_back(options.weighted ? std::sqrt(n) / r.stdXPx : 1.0);
    problem.sqrtWy.push_back(options.weighted ? std::sqrt(n) / r.stdYPx : 1.0);
  }
  out.positionsUsed = problem.points.size();
  if (out.positionsMissing > 0 && !options.allowMissingPositions) {
    out.reason = "the grid has " + std::to_string(out.positionsMissing) + " missing position(s): " + missing;
    return out;
  }
  const std::size_t m = 2 * problem.points.size();
  const std::size_t n = problem.free.size();
  if (problem.points.size() < options.minPositions || m <= n) {
    out.reason = std::to_string(problem.points.size()) + " positions with a centroid; the fit of " +
                 std::to_string(n) + " parameters needs at least " +
                 std::to_string(std::max(options.minPositions, n / 2 + 1));
    return out;
  }

  const auto mi = static_cast<Eigen::Index>(m), ni = static_cast<Eigen::Index>(n);
  Eigen::VectorXd dev = Eigen::VectorXd::Zero(ni);
  Eigen::MatrixXd jac(mi, ni);
  if (auto s = problem.jacobian(dev, jac); !s) {
    out.reason = "the nominal geometry cannot image the grid: " + s.error().message;
    return out;
  }
  // Refuse a degenerate set before solving: the solve would only return an arbitrary point of a
  // valley and meaningless errors.
  if (const Conditioning c = condition(jac); c.ratio < options.degeneracyThreshold) {
    out.conditionNumber = c.ratio > 0.0 ? 1.0 / c.ratio : 0.0;
    out.reason = "the free parameters are degenerate on this grid (normalised singular value ratio " +
                 sci(c.ratio) + "): " + weakestCombination(c, problem.free) +
                 "; hold one of them at its nominal value";
    return out;
  }

  std::string failure;
  Functor functor(problem, static_cast<int>(n), static_cast<int>(m), &failure);
  Eigen::LevenbergMarquardt<Functor> lm(functor);
  lm.setMaxfev(options.maxFunctionEvaluations);
  lm.setXtol(1e-14);
  lm.setFtol(1e-14);
  const auto status = lm.minimize(dev);
  out.iterations = static_cast<int>(lm.iterations());
  out.functionEvaluations = static_cast<int>(lm.nfev());
  out.params = problem.paramsAt(dev);
  using LS = Eigen::LevenbergMarquardtSpace::Status;
  if (status == LS::UserAsked) {
    out.reason = "the fit left the geometry's valid range: " + failure;
    return out;
  }
  if (status == LS::ImproperInputParameters) {
    out.reason = "the minimiser refused its input";
    return out;
  }

  Eigen::VectorXd res(mi);
  if (auto s = problem.residuals(dev, res); !s) {
    out.reason = "the fitted geometry cannot image the grid: " + s.error().message;
    return out;
  }
  if (auto s = problem.jacobian(dev, jac); !s) {
    out.reason = "the fitted geometry cannot image the grid: " + s.error().message;
    return out;
  }
  const Conditioning c = condition(jac);
  out.conditionNumber = c.ratio > 0.0 ? 1.0 / c.ratio : 0.0;

  // Unweighted per-position residuals, measured - model.
  double sx = 0.0, sy = 0.0;
  for (std::size_t i = 0, k = 0; i < records.size(); ++i) {
    if (!out.residuals[i].present) continue;
    const auto r = static_cast<Eigen::Index>(2 * k);
    out.residuals[i].dxPx = -res[r] / problem.sqrtWx[k];
    out.residuals[i].dyPx = -res[r + 1] / problem.sqrtWy[k];
    sx += out.residuals[i].dxPx * out.residuals[i].dxPx;
    sy += out.residuals[i].dyPx * out.residuals[i].dyPx;
    ++k;
  }
  const double np = static_cast<double>(problem.points.size());
  out.rmsResidualXPx = std::sqrt(sx / np);
  out.rmsResidualYPx = std::sqrt(sy / np);
  out.rmsResidualPx = std::sqrt((sx + sy) / (2.0 * np));
  out.degreesOfFreedom = static_cast<int>(m - n);
  out.residualVariance = res.squaredNorm() / out.degreesOfFreedom;

  // cov = s^2 (J^T J)^-1 through the SVD of the column-normalised J, which stays accurate when
  // parameters of very different scales (f in px, k1 dimensionless) share one matrix.
  const Eigen::VectorXd inv2 = c.singular.array().square().inverse();
  const Eigen::MatrixXd core = c.v * inv2.asDiagonal() * c.v.transpose();
  Eigen::MatrixXd cov(ni, ni);
  for (Eigen::Index a = 0; a < ni; ++a)
    for (Eigen::Index b = 0; b < ni; ++b)
      cov(a, b) = out.residualVariance * core(a, b) / (c.colNorms[a] * c.colNorms[b]);
  out.correlation.resize(ni, ni);
  for (Eigen::Index a = 0; a < ni; ++a) {
    out.standardErrors[index(problem.free[static_cast<std::size_t>(a)])] = std::sqrt(cov(a, a));
    for (Eigen::Index b = 0; b < ni; ++b) {
      const double d = std::sqrt(cov(a, a) * cov(b, b));
      out.correlation(a, b) = d > 0.0 ? cov(a, b) / d : (a == b ? 1.0 : 0.0);
    }
  }

  if (c.ratio < options.degeneracyThreshold) {
    out.reason =
        "the free parameters became degenerate at the solution: " + weakestCombination(c, problem.free);
    return out;
  }
  if (status == LS::TooManyFunctionEvaluation) {
    out.reason =
        "no convergence within " + std::to_string(options.maxFunctionEvaluations) + " function evaluations";
    return out;
  }
  out.usable = true;
  return out;
}

Result<std::vector<TurntableAngles>> squareGrid(double halfSpanDeg, double stepDeg) {
  if (!std::isfinite(halfSpanDeg) || !std::isfinite(stepDeg) || halfSpanDeg < 0.0 || stepDeg <= 0.0)
    return fail(Errc::InvalidArgument, "squareGrid: half span " + str(halfSpanDeg) + " deg and step " +
                                           str(stepDeg) + " deg must be finite, >= 0 and > 0");
  const double cells = halfSpanDeg / stepDeg;
  const long half = std::lround(std::floor(cells + 1e-9));
  if (half > 500) return fail(Errc::InvalidArgument, "squareGrid: more than 1001 positions per axis");
  std::vector<TurntableAngles> out;
  for (long i = -half; i <= half; ++i)
    for (long o = -half; o <= half; ++o)
      out.push_back(TurntableAngles{static_cast<double>(o) * stepDeg, static_cast<double>(i) * stepDeg});
  return out;
}

Result<std::vector<GridRecord>> gridRecordsFromGeometry(const BenchGeometry& geometry,
                                                        std::span<const TurntableAngles> positions) {
  std::vector<GridRecord> out;
  out.reserve(positions.size());
  for (const auto& a : positions) {
    auto p = geometry.imagePoint(a.outerDeg, a.innerDeg);
    if (!p) return tl::unexpected(p.error());
    out.push_back(GridRecord{a.outerDeg, a.innerDeg, p->xPx, p->yPx, 0.0, 0.0, 1});
  }
  return out;
}

}  // namespace sb::analysis
