# The contact-dynamics engine (docs/engine.md): bodies, detection, the NLGS solve and its
# partitioned form, the world and its snapshots. It depends on nothing above geometry/.
add_library(granular_engine STATIC
  anderson_iteration.cpp
  box_scene.cpp
  broad_phase.cpp
  contact_set.cpp
  hot_rows.cpp
  narrow_phase.cpp
  neighbour_list.cpp
  nlgs.cpp
  nlgs_anderson.cpp
  nlgs_partitioned.cpp
  settings.cpp
  thread_team.cpp
  world.cpp
  world_snapshot.cpp
)
find_package(Threads REQUIRED)
target_link_libraries(granular_engine PUBLIC granular_geometry spdlog::spdlog Threads::Threads)
target_compile_options(granular_engine PRIVATE ${GRANULAR_WARNINGS})
