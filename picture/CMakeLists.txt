# SVG pictures (docs/pictures.md): the writer, a frame with its force network, polar plots of
# the angular distributions, and the time-versus-error Pareto plot. Plain string writers.
add_library(granular_picture STATIC
  frame_picture.cpp
  pareto_plot.cpp
  polar_plot.cpp
  xy_plot.cpp
  svg_writer.cpp
)
target_link_libraries(granular_picture PUBLIC granular_analysis)
target_compile_options(granular_picture PRIVATE ${GRANULAR_WARNINGS})
