# `import volflow`: the module builds into build/<preset>/python, installs into the interpreter's
# dist-packages under the install prefix, and its pytest suite is one ctest entry.
pybind11_add_module(volflow_python MODULE NO_EXTRAS volflow_module.cpp)
set_target_properties(volflow_python PROPERTIES OUTPUT_NAME volflow
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(volflow_python PRIVATE vf_passes vf_datasets vf_engine
                      nlohmann_json::nlohmann_json)
vf_target_defaults(volflow_python)

set(VF_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where cmake --install puts the module, relative to the prefix")
install(TARGETS volflow_python LIBRARY DESTINATION ${VF_PYTHON_INSTALL_DIR} COMPONENT python)
# The image I/O module beside the extension, where engine/image_io.cpp looks first.
install(TARGETS volflow_image_io LIBRARY DESTINATION ${VF_PYTHON_INSTALL_DIR} COMPONENT python)

if(VF_BUILD_TESTS)
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    LABELS python TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;VF_VOLFLOW_EXE=$<TARGET_FILE:volflow>;VF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
