# The contact-dynamics engine: pure C++ with Eigen, no service dependencies.
add_library(solver
  box_scene.cpp
  broad_phase.cpp
  contact_set.cpp
  narrow_phase.cpp
  neighbour_list.cpp
  nlgs.cpp
  settings.cpp
  shape.cpp
  world.cpp
  world_snapshot.cpp
)
target_include_directories(solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(solver PUBLIC Eigen3::Eigen spdlog::spdlog)
target_compile_options(solver PRIVATE ${GRANULAR_WARNINGS})
