# The bottom layer: 2D vectors, the periodic boundary and the grains' shapes with their exact
# areas and moments. Shared by the engine and the analysis, which know nothing of each other.
add_library(granular_geometry STATIC shape.cpp)
target_include_directories(granular_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_geometry PUBLIC Eigen3::Eigen)
target_compile_options(granular_geometry PRIVATE ${GRANULAR_WARNINGS})
