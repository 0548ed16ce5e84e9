# Google Benchmark micro-benchmarks (the harness itself is `volflow bench`).
file(GLOB VF_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(source ${VF_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE vf_passes vf_datasets vf_engine benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE VF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  vf_target_defaults(${name})
endforeach()
