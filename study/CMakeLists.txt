# The study file (proto/README.md): its JSON form, validation, expansion into runs and the
# canonical run hash; and a run's time-series rows as the service's messages (metric_row.hpp).
add_library(granular_study STATIC
  sha256.cpp
  paper_campaign.cpp
  study_json.cpp
  study_runs.cpp
  study_validation.cpp
)
target_link_libraries(granular_study
  PUBLIC granular_proto granular_service_proto granular_protocol
  PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto
)
target_compile_options(granular_study PRIVATE ${GRANULAR_WARNINGS})
