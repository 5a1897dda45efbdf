#include "client/report_scaling.hpp"

#include <spdlog/spdlog.h>

#include <map>
#include <stdexcept>

#include "client/report_analysis.hpp"
#include "client/rpc_error.hpp"

namespace granular::client {

namespace v1 = granular::v1;

ScalingRuns scaling_runs(Connection& connection, const v1::StudyRecord& record,
                         const v1::GetResultsResponse& results, bool steady_only) {
  const ShapeCase shape_case = record.study().case_() == v1::Study::A ? ShapeCase::A : ShapeCase::B;
  std::map<std::string, const v1::RunResult*> by_name;
  for (const v1::RunResult& r : results.results())
    if (!by_name.emplace(r.name(), &r).second)
      throw ClientError(kExitFailure, "study " + record.id() + " has two results named " +
                                          r.name() + " (" + by_name.at(r.name())->run_id() +
                                          " and " + r.run_id() + ")");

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
      // The window's anisotropies only: no orientation history.
      const report::RunMicro m = fetch_run_micro(connection, key, r.from_strain(), false);
      v.micro = true;
      v.a_branch = m.a_branch;
      v.a_radial = m.a_radial;
      v.a_orthoradial = m.a_orthoradial;
      v.a_length = m.a_length;
      spdlog::info("report: analysed the steady window of run {} ({})", r.run_id(), r.name());
    }
    return values.emplace(r.run_id(), v).first->second;
  };

  // A scaled sample is named by its prototype and its method (study/study_runs.hpp,
  // expand_study): "A-S0.600-seed1" and "A-S0.600-seed1-parallel". Its results name both.
  ScalingRuns out;
  std::map<std::string, int> scaled_of;  // prototype name -> its scaled samples with a result
  for (const v1::RunResult& r : results.results()) {
    std::string method, prototype_name;
    for (const std::string& key : report::scaling_method_keys()) {
      const std::string suffix = "-" + key;
      if (r.name().size() > suffix.size() &&
          r.name().compare(r.name().size() - suffix.size(), suffix.size(), suffix) == 0) {
        method = key;
        prototype_name = r.name().substr(0, r.name().size() - suffix.size());
      }
    }
    if (method.empty()) continue;  // a prototype
    const auto proto = by_name.find(prototype_name);
    if (proto == by_name.end()) {
      ++out.unpaired;
      continue;
    }
    if (proto->second->seed() != r.seed())
      throw ClientError(kExitFailure, "run " + r.run_id() + " (" + r.name() + ") has seed " +
                                          std::to_string(r.seed()) + ", its prototype " +
                                          proto->second->run_id() + " seed " +
                                          std::to_string(proto->second->seed()));
    report::ScaledPair p;
    p.shape_case = shape_case;
    p.size_span = proto->second->size_span();
    p.seed = r.seed();
    p.method = method;
    p.study = record.id();
    try {
      p.prototype = values_of(*proto->second);
      p.scaled = values_of(r);
    } catch (const std::invalid_argument& e) {
      throw ClientError(kExitBadRequest, e.what());  // an analysis the report cannot read
    }
    out.pairs.push_back(std::move(p));
  }
  return out;
}

}  // namespace granular::client
