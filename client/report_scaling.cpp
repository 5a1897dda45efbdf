#include "client/report_scaling.hpp"

#include <spdlog/spdlog.h>

#include <map>

#include "client/report_analysis.hpp"
#include "client/rpc_error.hpp"
#include "study/study_error.hpp"
#include "study/study_runs.hpp"

namespace granular::client {

namespace v1 = granular::v1;

ScalingRuns scaling_runs(Connection& connection, const v1::StudyRecord& record,
                         const v1::GetResultsResponse& results, bool steady_only) {
  std::vector<StudyRun> expansion;
  try {
    // The stored study has its defaults filled in: it expands to the names it was stored with.
    expansion = expand_study(record.study());
  } catch (const StudyError& e) {
    throw ClientError(kExitFailure, "study " + record.id() + " no longer expands: " + e.what());
  }
  std::map<std::string, const v1::RunResult*> by_name;
  for (const v1::RunResult& r : results.results())
    by_name[r.name()] = &r;
  const ShapeCase shape_case = record.study().case_() == v1::Study::A ? ShapeCase::A : ShapeCase::B;

  std::map<std::string, report::ScalingValues> values;  // by run id: a prototype serves five
  const auto values_of = [&](const v1::RunResult& r) -> const report::ScalingValues& {
    auto at = values.find(r.run_id());
    if (at != values.end()) return at->second;
    report::ScalingValues v;
    v.run_id = r.run_id();
    v.q_over_p = {r.q_over_p().mean(), r.q_over_p().std()};
    v.solid_fraction = {r.solid_fraction().mean(), r.solid_fraction().std()};
    v.coordination = {r.coordination().mean(), r.coordination().std()};
    v.floating_fraction = {r.floating_fraction().mean(), r.floating_fraction().std()};
    if (!steady_only) {
      report::RunKey key;
      key.shape_case = shape_case;
      key.size_span = r.size_span();
      key.seed = r.seed();
      key.run_id = r.run_id();
      const report::RunMicro m = fetch_run_micro(connection, key, r.from_strain());
      v.micro = true;
      v.a_branch = m.a_branch;
      v.a_radial = m.a_radial;
      v.a_orthoradial = m.a_orthoradial;
      v.a_length = m.a_length;
      spdlog::info("report: analysed the steady window of run {} ({})", r.run_id(), r.name());
    }
    return values.emplace(r.run_id(), v).first->second;
  };

  ScalingRuns out;
  for (const StudyRun& run : expansion) {
    if (run.method.empty()) continue;
    const StudyRun& prototype = expansion[run.prototype];
    const auto scaled = by_name.find(run.name);
    const auto proto = by_name.find(prototype.name);
    if (scaled == by_name.end() || proto == by_name.end()) {
      ++out.unpaired;
      continue;
    }
    report::ScaledPair p;
    p.shape_case = shape_case;
    p.size_span = prototype.params.size_span;
    p.seed = prototype.params.seed;
    p.method = run.method;
    p.prototype = values_of(*proto->second);
    p.scaled = values_of(*scaled->second);
    out.pairs.push_back(std::move(p));
  }
  return out;
}

}  // namespace granular::client
