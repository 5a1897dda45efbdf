// The store's records as the service's messages, and back.
#pragma once

#include "db/types.hpp"
#include "granular/v1/service.pb.h"

namespace granular::server {

v1::RunState to_proto(db::RunState state);
v1::RunCounts to_proto(const db::RunCounts& counts);
// The study message is parsed back from the stored JSON.
v1::StudyRecord to_proto(const db::StudySummary& summary, const std::string& study_json);
v1::RunRecord to_proto(const db::RunRecord& run, double target_strain);
v1::MetricRow to_proto(const db::MetricRow& row);
db::MetricRow from_proto(const v1::MetricRow& row);
// The stored result of a run, with the compression figures read from its JSON details.
v1::RunResult to_proto(const db::StudyResultRow& row);
db::RunResult from_proto(const v1::RunResult& result);

}  // namespace granular::server
