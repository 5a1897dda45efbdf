#include "server/metrics.hpp"

#include "access/status_names.hpp"
#include "server/clock.hpp"

#include <charconv>
#include <sstream>

namespace granular::server {

namespace {

std::string code_name(int code) {
  return std::string(access::status_code_name(static_cast<grpc::StatusCode>(code)));
}

// Doubles in their shortest form that reads back exactly (0.1, not 0.10000000000000001): the
// bucket bounds are matched as text by queries (le="0.1").
std::string number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

class Writer {
 public:
  void family(const char* name, const char* type, const char* help) {
    out_ << "# HELP " << name << ' ' << help << '\n' << "# TYPE " << name << ' ' << type << '\n';
  }
  void sample(const std::string& name, const std::string& labels, const std::string& value) {
    out_ << name;
    if (!labels.empty()) out_ << '{' << labels << '}';
    out_ << ' ' << value << '\n';
  }
  void sample(const std::string& name, const std::string& labels, std::int64_t value) {
    sample(name, labels, std::to_string(value));
  }
  std::string text() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

std::string label(const char* key, const std::string& value) {
  return std::string(key) + "=\"" + label_value(value) + "\"";
}

}  // namespace

std::string label_value(const std::string& value) {
  std::string out;
  out.reserve(value.size());
  for (char c : value) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '"')
      out += "\\\"";
    else if (c == '\n')
      out += "\\n";
    else
      out += c;
  }
  return out;
}

std::string metrics_text(const MetricsInput& in) {
  Writer w;
  const db::StoreGauges& g = in.store;

  w.family("granular_studies", "gauge", "Studies by state.");
  const std::pair<const char*, std::int64_t> studies[] = {{"QUEUED", g.studies_queued},
                                                          {"RUNNING", g.studies_running},
                                                          {"SUCCEEDED", g.studies_succeeded},
                                                          {"FAILED", g.studies_failed},
                                                          {"CANCELLED", g.studies_cancelled}};
  for (const auto& [state, n] : studies)
    w.sample("granular_studies", label("state", state), n);

  w.family("granular_runs", "gauge", "Runs by state, over every study.");
  const std::pair<const char*, std::int64_t> runs[] = {{"QUEUED", g.runs.queued},
                                                       {"RUNNING", g.runs.running},
                                                       {"SUCCEEDED", g.runs.succeeded},
                                                       {"FAILED", g.runs.failed},
                                                       {"CANCELLED", g.runs.cancelled}};
  for (const auto& [state, n] : runs)
    w.sample("granular_runs", label("state", state), n);

  w.family("granular_queue_depth", "gauge",
           "Queued runs a worker may claim now (not waiting on an identical run, study not "
           "cancelled).");
  w.sample("granular_queue_depth", "", g.claimable);
  w.family("granular_workers_connected", "gauge", "Workers heard from within one lease period.");
  w.sample("granular_workers_connected", "", g.workers_seen);
  w.family("granular_workers_registered", "gauge", "Workers that ever registered.");
  w.sample("granular_workers_registered", "", g.workers_known);
  w.family("granular_leases_expiring", "gauge",
           "Running runs whose lease ends within two heartbeat periods unless renewed.");
  w.sample("granular_leases_expiring", "", g.leases_expiring);
  w.family("granular_leases_expired_total", "counter",
           "Leases expired since the server started (their runs requeued or failed).");
  w.sample("granular_leases_expired_total", "", in.leases_expired_total);

  // Labels that change during a run (its phase) go on an info gauge of their own, so the
  // numbers of one run stay one series each.
  w.family("granular_run_info", "gauge",
           "A running run: its name, worker and phase as labels, value 1.");
  for (const v1::RunProgress& p : in.running)
    w.sample("granular_run_info",
             label("run", p.run_id()) + "," + label("name", p.name()) + "," +
                 label("worker", p.worker()) + "," + label("phase", p.phase()),
             1);
  w.family("granular_run_strain", "gauge", "Shear strain reached by a running run.");
  for (const v1::RunProgress& p : in.running)
    w.sample("granular_run_strain", label("run", p.run_id()), number(p.strain()));
  w.family("granular_run_target_strain", "gauge", "Shear strain a running run goes to.");
  for (const v1::RunProgress& p : in.running)
    w.sample("granular_run_target_strain", label("run", p.run_id()), number(p.target_strain()));
  w.family("granular_run_steps_per_second", "gauge", "Time steps per second of a running run.");
  for (const v1::RunProgress& p : in.running)
    w.sample("granular_run_steps_per_second", label("run", p.run_id()),
             number(p.steps_per_second()));

  w.family("granular_rpc_calls_total", "counter", "Calls answered, by method and status code.");
  for (const auto& [method, m] : in.rpcs)
    for (const auto& [code, n] : m.calls_by_code)
      w.sample("granular_rpc_calls_total",
               label("method", method) + "," + label("code", code_name(code)), n);
  w.family("granular_rpc_duration_seconds", "histogram",
           "Time from a call's arrival to the end of its answer (a stream: to its end).");
  for (const auto& [method, m] : in.rpcs) {
    std::int64_t cumulative = 0;
    for (std::size_t b = 0; b < RpcStats::kBuckets.size(); ++b) {
      cumulative += m.buckets[b];
      w.sample("granular_rpc_duration_seconds_bucket",
               label("method", method) + "," + label("le", number(RpcStats::kBuckets[b])),
               cumulative);
    }
    w.sample("granular_rpc_duration_seconds_bucket",
             label("method", method) + "," + label("le", "+Inf"), m.calls);
    w.sample("granular_rpc_duration_seconds_sum", label("method", method), number(m.seconds));
    w.sample("granular_rpc_duration_seconds_count", label("method", method), m.calls);
  }

  w.family("granular_store_bytes", "gauge", "Size of the SQLite store and its write-ahead log.");
  w.sample("granular_store_bytes", "", in.store_file_bytes);
  w.family("granular_store_write_held_seconds", "gauge",
           "How long the write in progress has held the store (0: none).");
  w.sample("granular_store_write_held_seconds", "", number(double(in.write_held_ms) / 1000.0));
  w.family("granular_artifacts", "gauge", "Archives and checkpoints stored.");
  w.sample("granular_artifacts", "", g.artifacts);
  w.family("granular_artifact_bytes", "gauge", "Bytes of the archives and checkpoints stored.");
  w.sample("granular_artifact_bytes", "", g.artifact_bytes);
  return w.text();
}

MetricsInput gather_metrics(db::Store& store, const ProgressBoard& board, const RpcStats& rpcs,
                            std::chrono::milliseconds lease, std::chrono::milliseconds heartbeat,
                            const std::filesystem::path& data) {
  MetricsInput in;
  const std::int64_t now = now_ms();
  in.store = store.gauges(now, 2 * heartbeat.count(), lease.count());
  in.leases_expired_total = store.leases_expired_total();
  in.rpcs = rpcs.snapshot();
  for (v1::RunProgress& p : board.all()) {
    const std::optional<db::RunRecord> run = store.get_run(p.run_id());
    if (run && run->state == db::RunState::Running) in.running.push_back(std::move(p));
  }
  std::error_code ec;
  for (const char* suffix : {"", "-wal"}) {
    const auto bytes = std::filesystem::file_size(data / (std::string("granular.db") + suffix), ec);
    if (!ec) in.store_file_bytes += static_cast<std::int64_t>(bytes);
  }
  in.write_held_ms = store.write_held_ms();
  return in;
}

}  // namespace granular::server
