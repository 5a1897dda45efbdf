# The microstructure analysis (docs/analysis.md): every descriptor of a Frame, and their JSON
# form. It reads frames only: live worlds, archives and tests all hand it the same plain values,
# and it never includes the engine.
add_library(granular_analysis STATIC
  analysis_json.cpp
  contact_network.cpp
  fabric.cpp
  frame.cpp
  frame_analysis.cpp
  frame_stress.cpp
  grain_orientation.cpp
  shape_classes.cpp
  stress_state.cpp
)
target_link_libraries(granular_analysis PUBLIC granular_geometry nlohmann_json::nlohmann_json)
target_compile_options(granular_analysis PRIVATE ${GRANULAR_WARNINGS})
