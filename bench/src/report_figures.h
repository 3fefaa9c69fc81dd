#pragma once
// The report's figures from a session's data (pure: no drawing, no files): per S-curve scan the
// error against the true position with the fitted curve and the residual after compensation (the
// paper's Fig. 16 / 17), the harmonic amplitudes, Table 2 as a chart, the random error per
// position and the calibration residuals over the field before and after compensation.

#include <string>
#include <vector>

#include "report_chart.h"
#include "report_data.h"

namespace sb::app::report {

// In the order the page shows them; a part the session does not have gives no figure.
std::vector<Chart> reportCharts(const ReportData& data);

// A name made safe for a file name: letters, digits, '-' and '_' kept, anything else '_'.
std::string fileStem(const std::string& name);

}  // namespace sb::app::report
