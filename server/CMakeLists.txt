# The study server `granular-server`: StudyService and WorkerService over the store (db/), the
# artifact files, the archives (archive/), the analysis (analysis/) and its pictures (picture/).
add_library(granular_server_lib STATIC
  access_check.cpp
  archive_verifier.cpp
  artifact_check.cpp
  artifact_store.cpp
  frame_queries.cpp
  metrics.cpp
  metrics_http.cpp
  progress_board.cpp
  proto_mapping.cpp
  result_check.cpp
  rpc_stats.cpp
  rpc_status.cpp
  study_service.cpp
  worker_service.cpp
)
target_include_directories(granular_server_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_server_lib PUBLIC
  granular_study granular_db granular_archive granular_picture granular_access granular_http
  gRPC::grpc++ nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_options(granular_server_lib PRIVATE ${GRANULAR_WARNINGS})

add_executable(granular-server main.cpp)
target_link_libraries(granular-server PRIVATE granular_server_lib gRPC::grpc++_reflection CLI11::CLI11)
target_compile_options(granular-server PRIVATE ${GRANULAR_WARNINGS})
