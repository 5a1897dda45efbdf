add_executable(granular-worker main.cpp demo_command.cpp run_command.cpp)
target_link_libraries(granular-worker PRIVATE solver granular_proto CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(granular-worker PRIVATE ${GRANULAR_WARNINGS})
