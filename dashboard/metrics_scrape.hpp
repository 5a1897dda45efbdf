// The dashboard's status page reads granular-server's metrics endpoint (GET /metrics, the
// Prometheus text of server/metrics.hpp) and answers it as JSON: every family with its type,
// help and samples, and how long the scrape took.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace granular::dashboard {

class MetricsScrape {
 public:
  // `address`: "HOST:PORT" of the server's --metrics-listen; empty: none configured.
  explicit MetricsScrape(std::string address) : address_(std::move(address)) {}

  bool configured() const { return !address_.empty(); }
  const std::string& address() const { return address_; }

  // {address, scrape_ms, families: [{name, type, help, samples: [{name, labels, value}]}]}.
  // Throws std::runtime_error naming the address when the endpoint cannot be read or its text
  // does not parse.
  nlohmann::json scrape() const;

 private:
  std::string address_;
};

}  // namespace granular::dashboard
