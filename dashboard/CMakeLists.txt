# The dashboard `granular-dashboard`: web pages and a JSON API over the stored studies, read
# from granular-server through the public StudyService (study_reader.hpp), served over HTTP
# (http/); the server's metrics shown on its status page (metrics_scrape.hpp).
set(web_files web/index.html web/style.css web/app.js web/util.js web/plot.js web/pages.js)
string(REPLACE ";" "|" web_list "${web_files}")
set(web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${web_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${web_cpp} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}
          -DFILES=${web_list} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${web_files} embed_assets.cmake
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "Embedding the dashboard's web page"
  VERBATIM)

add_library(granular_dashboard_lib STATIC
  metrics_scrape.cpp
  prometheus_text.cpp
  proto_json.cpp
  routes.cpp
  study_reader.cpp
  watch_relay.cpp
  ${web_cpp}
)
target_include_directories(granular_dashboard_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granular_dashboard_lib PUBLIC
  granular_service_proto granular_access granular_http
  gRPC::grpc++ nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_options(granular_dashboard_lib PRIVATE ${GRANULAR_WARNINGS})

add_executable(granular-dashboard main.cpp)
target_link_libraries(granular-dashboard PRIVATE granular_dashboard_lib CLI11::CLI11)
target_compile_options(granular-dashboard PRIVATE ${GRANULAR_WARNINGS})
