# An HTTP server on its own thread (listener.hpp), over cpp-httplib (Debian's
# libcpp-httplib-dev): the server's metrics endpoint and the dashboard both serve through it.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
add_library(granular_http STATIC listener.cpp)
target_include_directories(granular_http PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_http PUBLIC PkgConfig::HTTPLIB)
target_compile_options(granular_http PRIVATE ${GRANULAR_WARNINGS})
