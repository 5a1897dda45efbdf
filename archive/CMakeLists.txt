# Run archives: the one place that knows the HDF5 layout (docs/archive.md).
add_library(granular_archive
  common.cpp
  h5.cpp
  reader.cpp
  verify.cpp
  writer.cpp
)
target_include_directories(granular_archive PUBLIC ${PROJECT_SOURCE_DIR})
# HDF5 is public although archive.hpp does not include it: tests and tools inspect archives
# with the raw C API (filters, damaged files) beside this library.
target_link_libraries(granular_archive
  PUBLIC granular_protocol hdf5::hdf5
  PRIVATE spdlog::spdlog
)
target_compile_options(granular_archive PRIVATE ${GRANULAR_WARNINGS})
