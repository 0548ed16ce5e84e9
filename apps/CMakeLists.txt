file(GLOB VF_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(volflow ${VF_APP_SOURCES})
target_link_libraries(volflow PRIVATE vf_bench_harness vf_distributed vf_passes vf_datasets
                      vf_engine CLI11::CLI11 nlohmann_json::nlohmann_json)
vf_target_defaults(volflow)
install(TARGETS volflow RUNTIME DESTINATION bin)
