# The service's messages (protobuf), and the study: its JSON form, validation, expansion into
# runs and the canonical run hash. Consumers include "granular/v1/study.pb.h" (generated) and
# "proto/study_json.hpp", "proto/study_validation.hpp", "proto/study_runs.hpp".
add_library(granular_proto
  sha256.cpp
  study_json.cpp
  study_runs.cpp
  study_validation.cpp
)

# Generates ${CMAKE_CURRENT_BINARY_DIR}/granular/v1/study.pb.{h,cc} (the path of the .proto
# below this folder, which is protoc's import root) and adds them to the target.
protobuf_generate(
  TARGET granular_proto
  LANGUAGE cpp
  PROTOS granular/v1/study.proto
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}
)

# The repository root ("proto/...", "solver/run_params.hpp"), and the generated headers as
# system headers so that our warning flags do not apply to them.
target_include_directories(granular_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_include_directories(granular_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(granular_proto
  PUBLIC protobuf::libprotobuf
  PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto
)

# Our warnings on the hand-written sources only; generated code is protoc's business.
set_source_files_properties(sha256.cpp study_json.cpp study_runs.cpp study_validation.cpp
  PROPERTIES COMPILE_OPTIONS "${GRANULAR_WARNINGS}")

# The gRPC services (granular/v1/service.proto) and the google.rpc error model they send.
# Generated: service.pb.{h,cc}, service.grpc.pb.{h,cc}, google/rpc/*.pb.{h,cc}.
add_library(granular_service_proto)
set(service_protos granular/v1/service.proto google/rpc/status.proto google/rpc/error_details.proto)
protobuf_generate(
  TARGET granular_service_proto
  LANGUAGE cpp
  PROTOS ${service_protos}
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}
)
protobuf_generate(
  TARGET granular_service_proto
  LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  PROTOS granular/v1/service.proto
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}
)
target_include_directories(granular_service_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(granular_service_proto PUBLIC granular_proto gRPC::grpc++)
