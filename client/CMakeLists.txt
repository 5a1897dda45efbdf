# The command-line client `granular` (docs/client.md): all of its logic in the library
# granular_client_lib, so that tests/client/ can test it; main.cpp only parses and dispatches.
add_library(granular_client_lib STATIC
  connection.cpp
  frame_commands.cpp
  result_commands.cpp
  rpc_error.cpp
  study_commands.cpp
  table.cpp
  watch_command.cpp
)
target_include_directories(granular_client_lib PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granular_client_lib
  PUBLIC granular_service_proto gRPC::grpc++ CLI11::CLI11 nlohmann_json::nlohmann_json
         spdlog::spdlog
)
target_compile_options(granular_client_lib PRIVATE ${GRANULAR_WARNINGS})

add_executable(granular main.cpp)
target_link_libraries(granular PRIVATE granular_client_lib)
target_compile_options(granular PRIVATE ${GRANULAR_WARNINGS})

# The client's tests live in tests/client/, outside the glob of tests/CMakeLists.txt (which
# links a fixed list of libraries), and are registered here with the label "unit".
if(GRANULAR_BUILD_TESTS)
  # The top level finds GTest and enables testing only after this folder is added.
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
  file(GLOB client_tests CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/client/*_test.cpp)
  foreach(src ${client_tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE granular_client_lib GTest::gtest GTest::gtest_main)
    target_compile_options(${name} PRIVATE ${GRANULAR_WARNINGS})
    gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  endforeach()
endif()
