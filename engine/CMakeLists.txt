# Core types, the flow-graph runtime, spatial indexes, integrators, config, image I/O.
file(GLOB_RECURSE VF_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vf_engine STATIC ${VF_ENGINE_SOURCES})
target_include_directories(vf_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vf_engine PUBLIC TBB::tbb glm::glm Threads::Threads
                      PRIVATE embree nlohmann_json::nlohmann_json PkgConfig::OIIO ZLIB::ZLIB)
vf_target_defaults(vf_engine)
# The over blend must round the same in every build and on every rank: no FMA contraction, and
# compiled on its own so that no unity neighbour changes that.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/over_blend.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off SKIP_UNITY_BUILD_INCLUSION ON)
