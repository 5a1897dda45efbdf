// A reader of the Prometheus text format (version 0.0.4), strict enough to check what
// granular-server writes on /metrics (server/metrics.hpp): every sample's family announced by
// # HELP and # TYPE before it, names and label names of the allowed characters, label values
// with their escapes, numbers that parse, no sample twice, each histogram's +Inf bucket equal to
// its _count. The dashboard's status page shows the server's metrics through it, and the tests
// check the server's text with it.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace granular::dashboard {

struct PromSample {
  std::string name;
  std::map<std::string, std::string> labels;
  double value = 0.0;
};

struct PromText {
  std::map<std::string, std::string> types;  // family -> counter, gauge, histogram
  std::map<std::string, std::string> help;   // family -> its # HELP text
  std::vector<PromSample> samples;

  // The value of the one sample of that name whose labels include `labels`; throws
  // std::runtime_error when none or several match.
  double value(const std::string& name,
               const std::map<std::string, std::string>& labels = {}) const;
};

// Throws std::runtime_error naming the line at fault.
PromText parse_prometheus_text(const std::string& text);

}  // namespace granular::dashboard
