include(GoogleTest)
# The pictures' tests parse the SVG output as XML.
find_package(tinyxml2 REQUIRED)

# One executable per test file. Files under unit/ carry the ctest label "unit", files under
# physics/ the label "physics" (exact or analytic references of the engine).
function(granular_add_tests dir label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  foreach(src ${sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE solver GTest::gtest GTest::gtest_main tinyxml2::tinyxml2)
    foreach(lib granular_proto granular_db granular_archive granular_analysis_json)
      if(TARGET ${lib})
        target_link_libraries(${name} PRIVATE ${lib})
      endif()
    endforeach()
    target_compile_options(${name} PRIVATE ${GRANULAR_WARNINGS})
    gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

granular_add_tests(unit unit)
# The harness pieces live in bench/ (no library of their own): compiled into their test.
target_sources(accuracy_harness_test PRIVATE ${CMAKE_SOURCE_DIR}/bench/steady_window.cpp
                                             ${CMAKE_SOURCE_DIR}/bench/pareto_plot.cpp)
granular_add_tests(physics physics)
# Numerical stability: the engine driven where it could break (docs/accuracy.md). CI runs the
# reduced sizes; GRANULAR_STABILITY_FULL=1 in the environment runs the full ones.
granular_add_tests(stability stability)

# Integration tests (tests/integration/, label "integration"): the real granular-server,
# `granular-worker serve` and granular processes on 127.0.0.1, with SQLite and HDF5 files in
# temporary folders. The binaries' paths are compiled in, and building a test builds them. They
# spawn simulations, so they run one at a time (RESOURCE_LOCK), never beside each other.
add_library(granular_integration_support STATIC integration/support/harness.cpp)
target_include_directories(granular_integration_support PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(granular_integration_support
  PUBLIC granular_service_proto gRPC::grpc++ GTest::gtest nlohmann_json::nlohmann_json hdf5::hdf5
  PRIVATE SQLite::SQLite3)
target_compile_definitions(granular_integration_support PUBLIC
  GRANULAR_SERVER_BIN="$<TARGET_FILE:granular-server>"
  GRANULAR_WORKER_BIN="$<TARGET_FILE:granular-worker>"
  GRANULAR_CLIENT_BIN="$<TARGET_FILE:granular>")
target_compile_options(granular_integration_support PRIVATE ${GRANULAR_WARNINGS})
add_dependencies(granular_integration_support granular-server granular-worker granular)

file(GLOB integration_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cpp)
foreach(src ${integration_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE granular_integration_support GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${GRANULAR_WARNINGS})
  add_dependencies(${name} granular-server granular-worker granular)
  gtest_discover_tests(${name} PROPERTIES LABELS integration TIMEOUT 300
                       RESOURCE_LOCK granular_integration DISCOVERY_TIMEOUT 60)
endforeach()
