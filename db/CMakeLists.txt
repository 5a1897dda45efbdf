# The server's store: SQLite schema, migrations and every SQL statement of the project
# (docs/store.md). Consumers include "db/store.hpp".
add_library(granular_db
  database.cpp
  filter.cpp
  metrics_store.cpp
  migrations.cpp
  run_queue.cpp
  store.cpp
  study_store.cpp
)
target_include_directories(granular_db PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_db PUBLIC SQLite::SQLite3 PRIVATE spdlog::spdlog)
target_compile_options(granular_db PRIVATE ${GRANULAR_WARNINGS})
