#include "analysis/fit_validation.h"

#include <cmath>
#include <string>
#include <vector>

namespace sb::analysis {

Result<OutOfSampleCheck> outOfSampleResidual(std::span<const double> xPx, std::span<const double> deltaPx,
                                             int harmonics, int folds) {
  const std::string name = "outOfSampleResidual";
  if (xPx.size() != deltaPx.size()) return fail(Errc::InvalidArgument, name + ": x and delta sizes differ");
  if (harmonics < 1 || harmonics > kMaxHarmonics)
    return fail(Errc::InvalidArgument, name + ": harmonics " + std::to_string(harmonics) + " outside 1 .. " +
                                           std::to_string(kMaxHarmonics));
  if (folds < 2 || static_cast<std::size_t>(folds) > xPx.size())
    return fail(Errc::InvalidArgument, name + ": folds " + std::to_string(folds) + " must be 2 .. " +
                                           std::to_string(xPx.size()) + " (the point count)");
  const auto all = fitHarmonics(xPx, deltaPx, harmonics);
  if (!all) return tl::unexpected(all.error());
  OutOfSampleCheck out;
  out.harmonics = harmonics;
  out.folds = folds;
  out.points = xPx.size();
  double ssrIn = 0.0;
  for (std::size_t i = 0; i < xPx.size(); ++i) ssrIn += std::pow(deltaPx[i] - all->model.valueAt(xPx[i]), 2);
  out.inSampleRmsPx = std::sqrt(ssrIn / static_cast<double>(xPx.size()));

  // Fold of point i: (i + pixel index) mod k. Plain i mod k would drop whole phases from a training
  // set when k divides the positions per pixel (alternate positions of a 0.02 px scan keep only 25
  // of its 50 phases); turning the assignment by one per pixel puts each phase in several folds.
  std::vector<int> fold(xPx.size());
  for (std::size_t i = 0; i < xPx.size(); ++i) {
    if (!std::isfinite(xPx[i]))
      return fail(Errc::InvalidArgument, name + ": x " + std::to_string(i) + " is not finite");
    const auto pixel = static_cast<long long>(std::floor(xPx[i] + 0.5));
    const long long k = folds;
    fold[i] = static_cast<int>(((static_cast<long long>(i) + pixel) % k + k) % k);
  }
  double ssrOut = 0.0;
  std::vector<double> tx, td;
  for (int f = 0; f < folds; ++f) {
    tx.clear();
    td.clear();
    for (std::size_t i = 0; i < xPx.size(); ++i) {
      if (fold[i] == f) continue;
      tx.push_back(xPx[i]);
      td.push_back(deltaPx[i]);
    }
    const auto fit = fitHarmonics(tx, td, harmonics);
    if (!fit)
      return fail(fit.error().code, name + ": fold " + std::to_string(f + 1) + " of " +
                                        std::to_string(folds) + ": " + fit.error().message);
    for (std::size_t i = 0; i < xPx.size(); ++i)
      if (fold[i] == f) ssrOut += std::pow(deltaPx[i] - fit->model.valueAt(xPx[i]), 2);
  }
  out.outOfSampleRmsPx = std::sqrt(ssrOut / static_cast<double>(xPx.size()));
  out.ratio = out.inSampleRmsPx > 0.0 ? out.outOfSampleRmsPx / out.inSampleRmsPx : 0.0;
  return out;
}

Result<OutOfSampleCheck> outOfSampleResidual(const ScurveExtraction& extraction, int harmonics, int folds) {
  std::vector<double> x, d;
  x.reserve(extraction.points.size());
  d.reserve(extraction.points.size());
  for (const auto& p : extraction.points) {
    x.push_back(p.truePx);
    d.push_back(p.errorPx);
  }
  return outOfSampleResidual(x, d, harmonics, folds);
}

}  // namespace sb::analysis
