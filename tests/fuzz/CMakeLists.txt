# The regression driver (an ordinary test, built everywhere) shares the fuzz entries.
target_sources(fuzz_regressions_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_entries.cpp)

# libFuzzer targets, one per reader family and the scene parser (the asan-ubsan preset builds them
# with clang), e.g.
#   build/asan-ubsan/tests/fuzz/off_fuzz -max_total_time=60 tests/fuzz/corpus/off
if(VF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "VF_FUZZ needs clang (libFuzzer); configure with the 'asan-ubsan' preset")
  endif()
  file(GLOB VF_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
  foreach(source ${VF_FUZZ_SOURCES})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_entries.cpp)
    target_link_libraries(${name} PRIVATE vf_datasets vf_engine)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    vf_target_defaults(${name})
  endforeach()
endif()
