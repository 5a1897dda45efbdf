#include "dashboard/metrics_scrape.hpp"

#include <httplib.h>

#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

#include "dashboard/prometheus_text.hpp"
#include "http/listener.hpp"

namespace granular::dashboard {

nlohmann::json MetricsScrape::scrape() const {
  const http::HostPort where = http::parse_host_port(address_, "metrics");
  const auto start = std::chrono::steady_clock::now();
  httplib::Client client(where.host, where.port);
  client.set_connection_timeout(5, 0);
  client.set_read_timeout(10, 0);
  const auto res = client.Get("/metrics");
  if (!res)
    throw std::runtime_error("metrics at " + address_ + ": " + httplib::to_string(res.error()));
  if (res->status != 200)
    throw std::runtime_error("metrics at " + address_ + ": HTTP " + std::to_string(res->status));
  const PromText text = parse_prometheus_text(res->body);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  // Samples by family; families in name order.
  std::map<std::string, nlohmann::json> samples;
  for (const auto& [family, type] : text.types)
    samples[family] = nlohmann::json::array();
  for (const PromSample& s : text.samples) {
    std::string family = s.name;
    if (!text.types.count(family)) {
      for (const char* suffix : {"_bucket", "_sum", "_count"}) {
        const std::string suf = suffix;
        if (family.size() > suf.size() && family.ends_with(suf) &&
            text.types.count(family.substr(0, family.size() - suf.size()))) {
          family = family.substr(0, family.size() - suf.size());
          break;
        }
      }
    }
    // JSON has no infinity: the +Inf bucket's bound is in its label; a value is never infinite.
    nlohmann::json value = std::isfinite(s.value) ? nlohmann::json(s.value) : nlohmann::json();
    samples[family].push_back({{"name", s.name}, {"labels", s.labels}, {"value", value}});
  }
  nlohmann::json families = nlohmann::json::array();
  for (const auto& [family, type] : text.types) {
    const auto help = text.help.find(family);
    families.push_back({{"name", family},
                        {"type", type},
                        {"help", help == text.help.end() ? "" : help->second},
                        {"samples", std::move(samples[family])}});
  }
  return {{"address", address_}, {"scrape_ms", ms}, {"families", std::move(families)}};
}

}  // namespace granular::dashboard
