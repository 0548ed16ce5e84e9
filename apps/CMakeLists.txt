file(GLOB VF_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(volflow ${VF_APP_SOURCES})
target_link_libraries(volflow PRIVATE vf_distributed vf_passes vf_datasets vf_engine CLI11::CLI11
                      nlohmann_json::nlohmann_json)
vf_target_defaults(volflow)
# The bench harness records the build type and finds bench/plot.py and the real data through these.
target_compile_definitions(volflow PRIVATE VF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VF_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
