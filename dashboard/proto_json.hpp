// The JSON form of the service's messages that the dashboard's API answers: protobuf's own JSON
// mapping with the .proto's field names (snake_case), every field printed (zeros and empty
// lists too, so a page need not guess defaults), enums by name. As in that mapping, 64-bit
// integers (steps, times in ms, seeds) are JSON strings.
#pragma once

#include <google/protobuf/message.h>

#include <nlohmann/json.hpp>

namespace granular::dashboard {

nlohmann::json to_json(const google::protobuf::Message& message);

}  // namespace granular::dashboard
