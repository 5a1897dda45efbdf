# The contact-dynamics engine: pure C++ with Eigen, no service dependencies.
add_library(solver
  box_scene.cpp
  broad_phase.cpp
  connectivity.cpp
  contact_set.cpp
  deposition.cpp
  frame.cpp
  narrow_phase.cpp
  neighbour_list.cpp
  nlgs.cpp
  sample.cpp
  settings.cpp
  shape.cpp
  simple_shear.cpp
  stress.cpp
  world.cpp
  world_snapshot.cpp
)
target_include_directories(solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(solver PUBLIC Eigen3::Eigen spdlog::spdlog)
target_compile_options(solver PRIVATE ${GRANULAR_WARNINGS})
