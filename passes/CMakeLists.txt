# Graph node bodies, one file per pass, and the wiring of each render method.
file(GLOB_RECURSE VF_PASSES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vf_passes STATIC ${VF_PASSES_SOURCES})
target_link_libraries(vf_passes PUBLIC vf_engine)
vf_target_defaults(vf_passes)
