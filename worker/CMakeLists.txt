# The worker's run driver (one loop for standalone and leased runs) and its service side (leases,
# reports, uploads) in a library, so tests can drive them.
add_library(granular_worker_lib STATIC leased_run.cpp run_driver.cpp run_report.cpp server_link.cpp)
target_include_directories(granular_worker_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_worker_lib PUBLIC
  granular_study granular_archive granular_access gRPC::grpc++
  nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_options(granular_worker_lib PRIVATE ${GRANULAR_WARNINGS})

add_executable(granular-worker main.cpp analyze_command.cpp demo_command.cpp export_command.cpp
                               run_command.cpp serve_command.cpp)
target_link_libraries(granular-worker PRIVATE granular_worker_lib granular_picture
                                              granular_vtk_export CLI11::CLI11
                                              nlohmann_json::nlohmann_json)
target_compile_options(granular-worker PRIVATE ${GRANULAR_WARNINGS})
