# The service's messages, generated from the .proto files of this folder (the only sources
# here): the study message (granular/v1/study.proto) and the gRPC services
# (granular/v1/service.proto) with the google.rpc error model they send. Consumers include
# "granular/v1/study.pb.h", "granular/v1/service.pb.h" and "granular/v1/service.grpc.pb.h".
add_library(granular_proto STATIC)

# Generates ${CMAKE_CURRENT_BINARY_DIR}/granular/v1/study.pb.{h,cc} (the path of the .proto
# below this folder, which is protoc's import root) and adds them to the target.
protobuf_generate(
  TARGET granular_proto
  LANGUAGE cpp
  PROTOS granular/v1/study.proto
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}
)

# The generated headers as system headers, so that our warning flags do not apply to them.
target_include_directories(granular_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(granular_proto PUBLIC protobuf::libprotobuf)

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
