# The report of a set of studies (docs/campaign.md): figures of the steady state and of the
# microstructure against the size span and the shape classes, with the paper's stated values
# and trend checks, as SVG, CSV and one HTML file. Plain data in, text out: the client fetches
# the results and the analyses and writes the files.
add_library(granular_report STATIC
  figure.cpp
  html_report.cpp
  microstructure_figures.cpp
  scaling_figures.cpp
  steady_figures.cpp
  trend_check.cpp
)
target_include_directories(granular_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_report PUBLIC granular_picture granular_protocol PRIVATE Eigen3::Eigen)
target_compile_options(granular_report PRIVATE ${GRANULAR_WARNINGS})
