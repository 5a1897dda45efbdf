#include "dashboard/proto_json.hpp"

#include <google/protobuf/util/json_util.h>

#include <stdexcept>
#include <string>

namespace granular::dashboard {

nlohmann::json to_json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string text;
  const auto status = google::protobuf::util::MessageToJsonString(message, &text, options);
  if (!status.ok())
    throw std::runtime_error("cannot write " + message.GetTypeName() +
                             " as JSON: " + std::string(status.message()));
  return nlohmann::json::parse(text);
}

}  // namespace granular::dashboard
