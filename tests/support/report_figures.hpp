// Finding a report's figure by its id and a trend check by the start of its claim, for the
// report's tests (tests/report/).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "report/figure.hpp"

namespace granular::report {

inline const Figure& figure(const std::vector<Figure>& figures, const std::string& id) {
  for (const Figure& f : figures)
    if (f.id == id) return f;
  throw std::runtime_error("no figure " + id);
}

inline const TrendCheck& trend(const Figure& f, const std::string& start) {
  for (const TrendCheck& t : f.trends)
    if (t.claim.rfind(start, 0) == 0) return t;
  throw std::runtime_error("no trend starting \"" + start + "\" in " + f.id);
}

}  // namespace granular::report
