# The contact-dynamics engine: pure C++ with Eigen, no service dependencies.
add_library(solver
  box_scene.cpp
  broad_phase.cpp
  connectivity.cpp
  contact_network.cpp
  contact_set.cpp
  deposition.cpp
  fabric.cpp
  frame_analysis.cpp
  frame.cpp
  frame_stress.cpp
  grain_orientation.cpp
  frame_picture.cpp
  narrow_phase.cpp
  neighbour_list.cpp
  nlgs.cpp
  nlgs_partitioned.cpp
  polar_plot.cpp
  sample.cpp
  settings.cpp
  shape.cpp
  shape_classes.cpp
  simple_shear.cpp
  stress.cpp
  svg_writer.cpp
  thread_team.cpp
  world.cpp
  world_snapshot.cpp
)
target_include_directories(solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
find_package(Threads REQUIRED)
target_link_libraries(solver PUBLIC Eigen3::Eigen spdlog::spdlog Threads::Threads)
target_compile_options(solver PRIVATE ${GRANULAR_WARNINGS})

# JSON form of the analysis results: a library of its own, so the engine does not depend on a
# JSON library.
add_library(granular_analysis_json STATIC analysis_json.cpp)
target_link_libraries(granular_analysis_json PUBLIC solver nlohmann_json::nlohmann_json)
target_compile_options(granular_analysis_json PRIVATE ${GRANULAR_WARNINGS})
