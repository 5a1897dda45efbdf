include(GoogleTest)
# The pictures' tests parse the SVG output as XML.
find_package(tinyxml2 REQUIRED)

# One executable per test file. Files under unit/ carry the ctest label "unit", files under
# physics/ the label "physics" (exact or analytic references of the engine).
function(granular_add_tests dir label)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  foreach(src ${sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE solver GTest::gtest GTest::gtest_main tinyxml2::tinyxml2)
    foreach(lib granular_proto granular_db granular_archive granular_analysis_json)
      if(TARGET ${lib})
        target_link_libraries(${name} PRIVATE ${lib})
      endif()
    endforeach()
    target_compile_options(${name} PRIVATE ${GRANULAR_WARNINGS})
    gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

granular_add_tests(unit unit)
granular_add_tests(physics physics)
# Numerical stability: the engine driven where it could break (docs/accuracy.md). CI runs the
# reduced sizes; GRANULAR_STABILITY_FULL=1 in the environment runs the full ones.
granular_add_tests(stability stability)
