# Core types, the flow-graph runtime, spatial indexes, integrators, config, image I/O.
file(GLOB_RECURSE VF_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vf_engine STATIC ${VF_ENGINE_SOURCES})
target_include_directories(vf_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vf_engine PUBLIC TBB::tbb glm::glm Threads::Threads
                      PRIVATE embree nlohmann_json::nlohmann_json PkgConfig::OIIO ZLIB::ZLIB)
vf_target_defaults(vf_engine)
