# File readers and writers, procedural generators.
file(GLOB VF_DATASETS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vf_datasets STATIC ${VF_DATASETS_SOURCES})
target_link_libraries(vf_datasets PUBLIC vf_engine
                      PRIVATE pugixml::pugixml ZLIB::ZLIB nlohmann_json::nlohmann_json)
vf_target_defaults(vf_datasets)
