// The server's metrics in the Prometheus text format (version 0.0.4), served on
// `granular-server --metrics-listen` at /metrics (server/metrics_http.hpp) for Prometheus or
// any scraper, and read by the dashboard's status page. The names, their labels and what they
// count are listed in docs/service.md ("Metrics").
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "db/store.hpp"
#include "db/types.hpp"
#include "granular/v1/service.pb.h"
#include "server/progress_board.hpp"
#include "server/rpc_stats.hpp"

namespace granular::server {

// Everything one scrape reports, gathered by the caller (main.cpp) at one moment.
struct MetricsInput {
  db::StoreGauges store;
  std::int64_t leases_expired_total = 0;
  std::map<std::string, RpcStats::Method> rpcs;
  std::vector<v1::RunProgress> running;  // the progress board: runs in flight
  std::int64_t store_file_bytes = 0;     // the SQLite file and its write-ahead log
  std::int64_t write_held_ms = 0;        // db::Store::write_held_ms
};

std::string metrics_text(const MetricsInput& in);

// One scrape's input from the server's parts: the store's gauges (leases expiring within two
// heartbeats, workers heard from within a lease), the calls, and the runs on the progress
// board that the store still has RUNNING (a run whose lease expired stays on the board until
// it is claimed again), the sizes of the store's files in `data`.
MetricsInput gather_metrics(db::Store& store, const ProgressBoard& board, const RpcStats& rpcs,
                            std::chrono::milliseconds lease, std::chrono::milliseconds heartbeat,
                            const std::filesystem::path& data);

// A label value as the text format wants it: backslash, double quote and newline escaped.
std::string label_value(const std::string& value);

}  // namespace granular::server
