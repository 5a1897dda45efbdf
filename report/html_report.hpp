// The report as one self-contained HTML file (docs/campaign.md): the studies, the settings and
// steady window they ran with, then every figure inline (SVG, no network), its trend checks as
// a table and a link to its CSV beside the file.
#pragma once

#include <string>
#include <vector>

#include "report/steady_figures.hpp"

namespace granular::report {

struct ReportContext {
  std::string title = "granular report";
  std::vector<std::string> studies;   // one line each: id and name
  std::vector<std::string> settings;  // one line each: what the runs ran with
  std::string generated;              // when, as text
};

std::string report_html(const ReportContext& context, const std::vector<Figure>& figures);

}  // namespace granular::report
