# The command-line client `granular` (docs/client.md): all of its logic in the library
# granular_client_lib, so that tests/client/ tests it; main.cpp only parses and dispatches.
add_library(granular_client_lib STATIC
  campaign_command.cpp
  connection.cpp
  frame_commands.cpp
  output_file.cpp
  report_analysis.cpp
  report_command.cpp
  report_scaling.cpp
  result_commands.cpp
  rpc_error.cpp
  safe_output.cpp
  study_commands.cpp
  table.cpp
  watch_command.cpp
)
target_include_directories(granular_client_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_client_lib
  PUBLIC granular_study granular_report granular_service_proto granular_access gRPC::grpc++ CLI11::CLI11 nlohmann_json::nlohmann_json
         spdlog::spdlog
)
target_compile_options(granular_client_lib PRIVATE ${GRANULAR_WARNINGS})

add_executable(granular main.cpp)
target_link_libraries(granular PRIVATE granular_client_lib)
target_compile_options(granular PRIVATE ${GRANULAR_WARNINGS})
