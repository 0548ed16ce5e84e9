# Core types, the flow-graph runtime, spatial indexes, integrators, config, image I/O.
file(GLOB_RECURSE VF_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM VF_ENGINE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/image_io_oiio.cpp)
add_library(vf_engine STATIC ${VF_ENGINE_SOURCES})
target_include_directories(vf_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vf_engine PUBLIC TBB::tbb glm::glm Threads::Threads ${CMAKE_DL_LIBS}
                      PRIVATE embree nlohmann_json::nlohmann_json ZLIB::ZLIB)
vf_target_defaults(vf_engine)

# Image I/O through OpenImageIO, a module that image_io.cpp loads on first use (image_io_module.h):
# programs that link vf_engine do not link OpenImageIO. Every program of the build finds it in
# build/<preset>/lib/volflow (beside itself or in ../lib/volflow); it installs to lib/volflow.
add_library(volflow_image_io MODULE ${CMAKE_CURRENT_SOURCE_DIR}/image_io_oiio.cpp)
set_target_properties(volflow_image_io PROPERTIES PREFIX ""
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/volflow)
target_include_directories(volflow_image_io PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(volflow_image_io PRIVATE PkgConfig::OIIO glm::glm)
vf_target_defaults(volflow_image_io)
add_dependencies(vf_engine volflow_image_io)
install(TARGETS volflow_image_io LIBRARY DESTINATION lib/volflow)
# The over blend must round the same in every build and on every rank: no FMA contraction, and
# compiled on its own so that no unity neighbour changes that.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/over_blend.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off SKIP_UNITY_BUILD_INCLUSION ON)
