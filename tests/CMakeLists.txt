# One GoogleTest executable per *_test.cpp so that a test file builds and fails on its own.
include(GoogleTest)
add_library(vf_test_support STATIC support/test_support.cpp)
target_link_libraries(vf_test_support PUBLIC vf_passes vf_datasets vf_engine GTest::gtest)
target_compile_definitions(vf_test_support PUBLIC VF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VF_VOLFLOW_EXE="$<TARGET_FILE:volflow>")
vf_target_defaults(vf_test_support)

file(GLOB_RECURSE VF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(source ${VF_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  get_filename_component(dir ${source} DIRECTORY)
  get_filename_component(group ${dir} NAME)
  add_executable(${name} ${source})
  # A test of the engine alone links only the engine, so that the ThreadSanitizer stage, which
  # builds the flow-graph test, does not build the readers and passes.
  file(READ ${source} test_text)
  string(REGEX MATCH "#include \"(passes|datasets|tests)/" needs_more "${test_text}")
  if(needs_more)
    target_link_libraries(${name} PRIVATE vf_test_support GTest::gtest_main)
  else()
    target_link_libraries(${name} PRIVATE vf_engine GTest::gtest_main)
  endif()
  # Only the tests that run the volflow command wait for it, so that a subset of tests (the
  # ThreadSanitizer stage) builds without the application.
  string(FIND "${test_text}" "runVolflow" runs_volflow)
  if(NOT runs_volflow EQUAL -1)
    add_dependencies(${name} volflow)
  endif()
  vf_target_defaults(${name})
  if(VF_TEST_PER_EXECUTABLE)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS ${group} TIMEOUT 900)
  else()
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS ${group} TIMEOUT 600)
  endif()
endforeach()
add_subdirectory(fuzz)
