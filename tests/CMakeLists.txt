# One GoogleTest executable per *_test.cpp so that a test file builds and fails on its own.
include(GoogleTest)
add_library(vf_test_support STATIC support/test_support.cpp)
target_link_libraries(vf_test_support PUBLIC vf_passes vf_datasets vf_engine GTest::gtest)
target_compile_definitions(vf_test_support PUBLIC VF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VF_VOLFLOW_EXE="$<TARGET_FILE:volflow>")
vf_target_defaults(vf_test_support)

file(GLOB_RECURSE VF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
# The mpirun tests need the MPI runtime and a launcher.
if(NOT VF_MPI)
  list(FILTER VF_TEST_SOURCES EXCLUDE REGEX "mpirun_test\\.cpp$")
endif()
# The ThreadSanitizer build (the tsan preset) registers only the tests that run threads: the graph
# runtime and every render method at several thread counts. They run with the ITT collector that
# makes oneTBB's hand-overs visible to TSan (tests/tsan/itt_tsan.cpp) and the suppressions for the
# accesses inside oneTBB's own headers (tests/tsan.supp); `cmake --build --preset tsan --target
# vf_tsan_tests` builds them, `ctest --preset tsan` runs them.
set(VF_TSAN_TESTS flow_graph_test render_threads_test)
if(VF_TSAN)
  add_library(vf_itt_tsan SHARED tsan/itt_tsan.cpp)
  vf_target_defaults(vf_itt_tsan)
  add_custom_target(vf_tsan_tests)
  add_dependencies(vf_tsan_tests vf_itt_tsan ${VF_TSAN_TESTS})
  set(VF_TSAN_ENVIRONMENT
      "TSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp halt_on_error=1 exitcode=66"
      "INTEL_LIBITTNOTIFY64=$<TARGET_FILE:vf_itt_tsan>")
endif()
foreach(source ${VF_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  get_filename_component(dir ${source} DIRECTORY)
  get_filename_component(group ${dir} NAME)
  add_executable(${name} ${source})
  # A test of the engine alone links only the engine, so that the ThreadSanitizer stage, which
  # builds the flow-graph test, does not build the readers and passes.
  file(READ ${source} test_text)
  string(REGEX MATCH "#include \"(passes|datasets|tests)/" needs_more "${test_text}")
  string(FIND "${test_text}" "#include \"distributed/" needs_distributed)
  if(NOT needs_distributed EQUAL -1)
    target_link_libraries(${name} PRIVATE vf_distributed vf_test_support GTest::gtest_main)
  elseif(needs_more)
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
  if(VF_TSAN)
    if(name IN_LIST VF_TSAN_TESTS)
      # The graph test is short: repeated, it meets more interleavings.
      set(repeat "")
      if(name STREQUAL flow_graph_test)
        set(repeat --gtest_repeat=3)
      endif()
      add_test(NAME ${name} COMMAND ${name} ${repeat})
      set_tests_properties(${name} PROPERTIES LABELS ${group} TIMEOUT 900
                           ENVIRONMENT "${VF_TSAN_ENVIRONMENT}")
    endif()
  elseif(VF_TEST_PER_EXECUTABLE)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS ${group} TIMEOUT 900)
  else()
    # An mpirun test bounds each launch with `timeout 60` too; a hang fails, never blocks.
    set(timeout 600)
    if(name MATCHES "mpirun_test$")
      set(timeout 240)
    endif()
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS ${group} TIMEOUT ${timeout})
  endif()
endforeach()
add_subdirectory(fuzz)
foreach(name mpirun_test mesh_mpirun_test)
  if(TARGET ${name})
    target_compile_definitions(${name} PRIVATE VF_MPIEXEC="${VF_MPIEXEC}")
  endif()
endforeach()
