add_executable(granular-worker main.cpp demo_command.cpp)
target_link_libraries(granular-worker PRIVATE solver CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(granular-worker PRIVATE ${GRANULAR_WARNINGS})
