# Graph node bodies, one file per pass, and the wiring of each render method.
file(GLOB_RECURSE VF_PASSES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vf_passes STATIC ${VF_PASSES_SOURCES})
target_link_libraries(vf_passes PUBLIC vf_engine)
vf_target_defaults(vf_passes)
# Pipeline blending must round exactly as the distributed compositors' fold (distributed/
# over_fold.cpp): both without FMA contraction, each compiled on its own.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/bricks/blend_pipeline.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off SKIP_UNITY_BUILD_INCLUSION ON)
