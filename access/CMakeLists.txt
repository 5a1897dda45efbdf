# Who may call the service (docs/service.md, "Security"): roles and bearer tokens (tokens.hpp),
# the clients' channels with TLS and the token on every call (channel.hpp), the server's
# credentials and the addresses it may listen on without them (server_security.hpp); the names
# of gRPC's status codes that both sides print (status_names.hpp).
add_library(granular_access STATIC
  channel.cpp
  server_security.cpp
  status_names.cpp
  tokens.cpp
)
target_include_directories(granular_access PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_access PUBLIC gRPC::grpc++)
target_compile_options(granular_access PRIVATE ${GRANULAR_WARNINGS})
