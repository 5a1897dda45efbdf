# libFuzzer targets (clang only: cmake -DGRANULAR_FUZZ=ON with CXX=clang++; deploy/fuzz.sh runs
# them). Each reads what a client or a worker may send the server; the whole project is then compiled with
# AddressSanitizer and UndefinedBehaviorSanitizer, so a fault anywhere below is caught.
add_executable(study_json_fuzz study_json_fuzz.cpp)
target_link_libraries(study_json_fuzz PRIVATE granular_study)
add_executable(study_message_fuzz study_message_fuzz.cpp)
target_link_libraries(study_message_fuzz PRIVATE granular_study)
add_executable(list_query_fuzz list_query_fuzz.cpp)
target_link_libraries(list_query_fuzz PRIVATE granular_db)
add_executable(archive_reader_fuzz archive_reader_fuzz.cpp)
target_link_libraries(archive_reader_fuzz PRIVATE granular_archive)
foreach(t study_json_fuzz study_message_fuzz list_query_fuzz archive_reader_fuzz)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
