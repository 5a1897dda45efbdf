# Run archives as VTK XML files and a ParaView time index (docs/paraview.md). The XML is
# written with plain streams: no VTK library is linked; names are escaped as the SVG writer
# escapes attributes (picture/svg_writer.hpp).
add_library(granular_vtk_export STATIC
  frame_vtk.cpp
  run_export.cpp
  vtk_xml.cpp
)
target_include_directories(granular_vtk_export PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_vtk_export PUBLIC granular_archive granular_analysis PRIVATE granular_picture spdlog::spdlog)
target_compile_options(granular_vtk_export PRIVATE ${GRANULAR_WARNINGS})
