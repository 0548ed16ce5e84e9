# The `volflow bench` harness (README.md here maps it), linked by the volflow application.
file(GLOB VF_BENCH_HARNESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vf_bench_harness STATIC ${VF_BENCH_HARNESS_SOURCES})
target_link_libraries(vf_bench_harness PUBLIC vf_passes vf_datasets vf_engine
                      nlohmann_json::nlohmann_json)
vf_target_defaults(vf_bench_harness)
# Records carry the build type; plot.py, the peer script and the real data are found from the
# source tree.
target_compile_definitions(vf_bench_harness PRIVATE VF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VF_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
