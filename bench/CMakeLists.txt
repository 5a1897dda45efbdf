add_library(bench_support STATIC dense_packing.cpp)
target_include_directories(bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_support PUBLIC granular_protocol)
target_compile_options(bench_support PRIVATE ${GRANULAR_WARNINGS})

# engine_bench has its own main (logging set-up); the others use benchmark_main.
add_executable(engine_bench engine_bench.cpp)
target_link_libraries(engine_bench PRIVATE bench_support benchmark::benchmark)
target_compile_options(engine_bench PRIVATE ${GRANULAR_WARNINGS})

foreach(name broad_phase_bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
    add_executable(${name} ${name}.cpp)
    target_link_libraries(${name} PRIVATE granular_engine benchmark::benchmark benchmark::benchmark_main)
    target_compile_options(${name} PRIVATE ${GRANULAR_WARNINGS})
  endif()
endforeach()

# The microstructure analysis on dense packings (docs/analysis.md, "Cost").
add_executable(analysis_bench analysis_bench.cpp)
target_link_libraries(analysis_bench PRIVATE bench_support benchmark::benchmark
                                             benchmark::benchmark_main)
target_compile_options(analysis_bench PRIVATE ${GRANULAR_WARNINGS})

# The time-versus-error harness (docs/accuracy.md): its own main, CLI11 for the options.
add_executable(accuracy_sweep accuracy_sweep.cpp steady_window.cpp)
target_link_libraries(accuracy_sweep PRIVATE bench_support granular_picture CLI11::CLI11)
target_compile_options(accuracy_sweep PRIVATE ${GRANULAR_WARNINGS})
# Settings certified over many seeds of that harness (docs/accuracy.md, "Certified settings").
add_executable(certify_settings certify_settings.cpp seed_ensemble.cpp)
target_link_libraries(certify_settings PRIVATE CLI11::CLI11)
target_include_directories(certify_settings PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(certify_settings PRIVATE ${GRANULAR_WARNINGS})

# The full paper run's cost, extrapolated from a few measured steps (docs/performance.md).
add_executable(paper_run_estimate paper_run_estimate.cpp)
target_link_libraries(paper_run_estimate PRIVATE bench_support CLI11::CLI11)
target_compile_options(paper_run_estimate PRIVATE ${GRANULAR_WARNINGS})

# The protocol campaign: many small runs judged by run health and on their own
# (docs/accuracy.md, "Run health").
add_executable(protocol_campaign protocol_campaign.cpp)
target_link_libraries(protocol_campaign PRIVATE granular_protocol CLI11::CLI11)
target_compile_options(protocol_campaign PRIVATE ${GRANULAR_WARNINGS})

# Sweeps per step of NLGS variants on one packing (docs/performance.md, "Contact solve").
add_executable(solver_variants solver_variants.cpp)
target_link_libraries(solver_variants PRIVATE bench_support CLI11::CLI11)
target_compile_options(solver_variants PRIVATE ${GRANULAR_WARNINGS})

# Newton's method against the accelerated NLGS on the problems of recorded steps
# (docs/performance.md, "Contact solve").
add_executable(newton_probe newton_probe.cpp)
target_link_libraries(newton_probe PRIVATE bench_support CLI11::CLI11 Eigen3::Eigen)
target_compile_options(newton_probe PRIVATE ${GRANULAR_WARNINGS})

# Where the error of a partly converged solve sits (engine/hot_rows.hpp).
add_executable(error_modes error_modes.cpp)
target_link_libraries(error_modes PRIVATE bench_support CLI11::CLI11 Eigen3::Eigen)
target_compile_options(error_modes PRIVATE ${GRANULAR_WARNINGS})
