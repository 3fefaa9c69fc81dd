#pragma once
// The paper's measured figures that the session's are set beside (Wei, Xu & Zhang 2013, section 4
// and 5, as /work/shared/reference/paper-digest.md quotes them): the text output of the analysis
// and the report both print them.

#include <array>

namespace sb::app::paper {

inline constexpr double kRandomErrorPx = 0.0036;  // mean std over 100 random positions, 20 readings each

// The centre x scan: eq. 16 fit and the compensation (Fig. 16 / 17).
inline constexpr double kCentreAmplitudePx = 0.062;
inline constexpr double kCentrePhaseRad = -2.56;
inline constexpr double kCentreStdBeforePx = 0.048;
inline constexpr double kCentreStdAfterPx = 0.027;
inline constexpr double kCentreImprovementPct = 43.8;

// Table 2: scans along x (inner frame at 0), each compensated with the centre model.
struct FieldRow {
  double outerDeg;
  double beforePx;
  double afterPx;
  double improvementPct;
};
inline constexpr std::array<FieldRow, 6> kTable2{{{0.0, 0.048, 0.027, 43.8},
                                                  {0.5, 0.047, 0.027, 42.6},
                                                  {2.0, 0.048, 0.028, 41.7},
                                                  {4.0, 0.048, 0.029, 39.6},
                                                  {6.0, 0.050, 0.031, 38.0},
                                                  {8.0, 0.056, 0.036, 35.7}}};

// Section 5: single-star accuracy (1 sigma, arcsec) over the 81-position grid.
struct Accuracy {
  double xArcsec;
  double yArcsec;
  double totalArcsec;
};
inline constexpr Accuracy kAccuracyBefore{3.1, 2.7, 4.1};
inline constexpr Accuracy kAccuracyAfter{2.0, 1.9, 2.8};
inline constexpr Accuracy kAccuracyImprovementPct{35.5, 29.6, 31.7};

}  // namespace sb::app::paper
