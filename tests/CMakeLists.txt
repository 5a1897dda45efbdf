include(GoogleTest)
# The pictures' tests parse the SVG output as XML.
find_package(tinyxml2 REQUIRED)

# Unit tests mirror the libraries: tests/LIB/ holds the tests of library LIB, built into one
# executable LIB_test linked with the libraries named here, label "unit".
function(granular_unit_tests dir)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  add_executable(${dir}_test ${sources})
  target_include_directories(${dir}_test PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${dir}_test PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_options(${dir}_test PRIVATE ${GRANULAR_WARNINGS})
  gtest_discover_tests(${dir}_test PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

# The layering of the libraries, checked on the include lines of the sources.
granular_unit_tests(architecture)
target_compile_definitions(architecture_test PRIVATE GRANULAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
granular_unit_tests(geometry granular_geometry)
granular_unit_tests(engine granular_engine)
target_compile_definitions(engine_test PRIVATE GRANULAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Analysis tests capture frames of small live worlds (protocol/capture_frame.hpp).
granular_unit_tests(analysis granular_analysis granular_protocol)
granular_unit_tests(picture granular_picture granular_protocol tinyxml2::tinyxml2)
granular_unit_tests(protocol granular_protocol)
target_compile_definitions(protocol_test PRIVATE GRANULAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
granular_unit_tests(study granular_study)
# The report parses its SVG as XML, like the pictures' tests.
granular_unit_tests(report granular_report tinyxml2::tinyxml2)
granular_unit_tests(db granular_db)
granular_unit_tests(archive granular_archive granular_protocol)
# The VTK export's tests parse its XML; the read-back with VTK's own Python readers follows below.
granular_unit_tests(vtk_export granular_vtk_export tinyxml2::tinyxml2)
# The export read back by VTK's own readers: a real short run (`granular-worker run --archive`)
# exported, its files read with Debian's python3-vtk9 (so /usr/bin/python3, not a python3 found
# first on PATH) and compared with an h5dump of its archive. Skipped, saying so, where VTK's
# Python bindings or h5dump are missing (exit 77). It runs a simulation, so not beside the
# integration tests.
add_test(NAME VtkExport.ReadBackWithVtk
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/vtk_export/read_back_test.py
                 --worker $<TARGET_FILE:granular-worker>
                 --study ${CMAKE_CURRENT_SOURCE_DIR}/vtk_export/tiny-study.json)
set_tests_properties(VtkExport.ReadBackWithVtk PROPERTIES LABELS integration TIMEOUT 120
                     SKIP_RETURN_CODE 77 RESOURCE_LOCK granular_integration)
granular_unit_tests(access granular_access)
granular_unit_tests(client granular_client_lib)
granular_unit_tests(dashboard granular_dashboard_lib granular_server_lib)
# The server's and the worker's libraries in process (tests/support/in_process_server.hpp).
granular_unit_tests(server granular_server_lib granular_dashboard_lib)
# The child-process archive check runs the real program.
target_compile_definitions(server_test PRIVATE GRANULAR_SERVER_BIN="$<TARGET_FILE:granular-server>")
add_dependencies(server_test granular-server)
granular_unit_tests(worker granular_worker_lib granular_server_lib)
# The harness pieces live in bench/ (no library of their own): compiled into their test.
granular_unit_tests(bench granular_protocol granular_picture tinyxml2::tinyxml2)
target_sources(bench_test PRIVATE ${PROJECT_SOURCE_DIR}/bench/steady_window.cpp
                                  ${PROJECT_SOURCE_DIR}/bench/seed_ensemble.cpp)

# Scenes with exact or analytic references (label "physics"), and the engine driven where it
# could break (label "stability": CI runs the reduced sizes; GRANULAR_STABILITY_FULL=1 in the
# environment runs the full ones). One executable per file: each is a scene of its own.
function(granular_scene_tests dir label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  foreach(src ${sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name} PRIVATE granular_protocol granular_study GTest::gtest
                                          GTest::gtest_main)
    target_compile_options(${name} PRIVATE ${GRANULAR_WARNINGS})
    gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

granular_scene_tests(physics physics)
granular_scene_tests(stability stability)

# The protocol campaign of bench/protocol_campaign.cpp, reduced: eight drawn small runs, each
# judged by run health and by the campaign's own reading of its rows; it fails when a departure
# is silent (run health says ok for a study validation accepts) or a run ends in an exception.
# The full campaign is the bench command of docs/accuracy.md ("Run health").
if(GRANULAR_BUILD_BENCH)  # the campaign program is built with the benchmarks
  add_test(NAME ProtocolCampaign.ReducedHasNoSilentDeparture
           COMMAND protocol_campaign --runs 8 --jobs 2 --strain 0.05 --max-shear-steps 500
                   --compress-steps 5000 --seed 7 --fail-on-silent)
  set_tests_properties(ProtocolCampaign.ReducedHasNoSilentDeparture PROPERTIES LABELS stability)
endif()

# Integration tests (tests/integration/, label "integration"): the real granular-server,
# `granular-worker serve` and granular processes on 127.0.0.1, with SQLite and HDF5 files in
# temporary folders. The binaries' paths are compiled in, and building a test builds them. They
# spawn simulations, so they run one at a time (RESOURCE_LOCK), never beside each other.
# The dashboard's browser tests drive Debian's chromium, headless (tests/support/headless_browser.hpp);
# without it they are skipped, saying so.
find_program(GRANULAR_CHROMIUM NAMES chromium chromium-browser google-chrome)
if(NOT GRANULAR_CHROMIUM)
  set(GRANULAR_CHROMIUM "")
  message(WARNING "chromium not found: the dashboard's browser tests will be skipped")
endif()
add_library(granular_integration_support STATIC integration/support/harness.cpp
                                               support/headless_browser.cpp)
target_include_directories(granular_integration_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_integration_support
  PUBLIC granular_study granular_archive granular_access granular_dashboard_lib gRPC::grpc++ GTest::gtest nlohmann_json::nlohmann_json hdf5::hdf5
  PRIVATE SQLite::SQLite3)
target_compile_definitions(granular_integration_support PUBLIC
  GRANULAR_SERVER_BIN="$<TARGET_FILE:granular-server>"
  GRANULAR_WORKER_BIN="$<TARGET_FILE:granular-worker>"
  GRANULAR_CLIENT_BIN="$<TARGET_FILE:granular>"
  GRANULAR_DASHBOARD_BIN="$<TARGET_FILE:granular-dashboard>"
  GRANULAR_CHROMIUM="${GRANULAR_CHROMIUM}"
  GRANULAR_TEST_ARTIFACTS="${CMAKE_BINARY_DIR}/test-artifacts")
target_compile_options(granular_integration_support PRIVATE ${GRANULAR_WARNINGS})
add_dependencies(granular_integration_support granular-server granular-worker granular
                 granular-dashboard)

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

# The worker job array under a real Slurm cluster (tests/slurm/, label "slurm"): workers sbatch'ed
# from deploy/slurm/granular-workers.sbatch, one scancel'ed mid-run. Opt-in: where no cluster
# answers sinfo it exits 77 and ctest reports it skipped (deploy/slurm/setup-local-cluster.sh
# makes a one-node cluster). Debian's python3, not whichever one PATH finds first.
add_test(NAME Slurm.WorkerArrayHandsBackAScancelledRun
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_cluster_test.py)
set_tests_properties(Slurm.WorkerArrayHandsBackAScancelledRun PROPERTIES
  LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 420 RESOURCE_LOCK granular_integration
  ENVIRONMENT "GRANULAR_SERVER_BIN=$<TARGET_FILE:granular-server>;GRANULAR_WORKER_BIN=$<TARGET_FILE:granular-worker>;GRANULAR_CLIENT_BIN=$<TARGET_FILE:granular>")

# The Python client's tests (clients/python/tests, pytest) against a real server and worker of
# this build: its stubs are regenerated from proto/ first (clients/python/generate_stubs.py).
# Debian's python3, which has python3-grpcio and python3-pytest. It runs simulations, so not
# beside the integration tests.
add_test(NAME PythonClient.Pytest
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
                 ${PROJECT_SOURCE_DIR}/clients/python/tests)
set_tests_properties(PythonClient.Pytest PROPERTIES
  LABELS integration TIMEOUT 600 RESOURCE_LOCK granular_integration
  ENVIRONMENT "GRANULAR_BUILD_DIR=${PROJECT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")

# The chaos soak (tests/soak/, label "soak"): many tiny runs through random SIGKILLs of workers
# and the server. The test command runs its reduced size; GRANULAR_SOAK_FULL=1 the full one.
add_executable(chaos_soak_test soak/chaos_soak_test.cpp)
target_link_libraries(chaos_soak_test PRIVATE granular_integration_support GTest::gtest_main)
target_compile_options(chaos_soak_test PRIVATE ${GRANULAR_WARNINGS})
add_dependencies(chaos_soak_test granular-server granular-worker granular)
gtest_discover_tests(chaos_soak_test PROPERTIES LABELS soak TIMEOUT 3600
                     RESOURCE_LOCK granular_integration DISCOVERY_TIMEOUT 60)
