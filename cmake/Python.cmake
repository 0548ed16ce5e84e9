# The Python module (python/) is built whenever pybind11 (pybind11-dev) and Debian's Python with
# its headers (python3-dev) are found. The sanitizer presets leave it out: an instrumented
# extension would need the sanitizer runtime preloaded into the interpreter.
option(VF_PYTHON "Build the Python module when pybind11 is found" ON)
set(VF_PYTHON_MODULE OFF)
if(VF_PYTHON AND NOT VF_SANITIZE AND NOT VF_TSAN AND NOT VF_FUZZ)
  # Debian's interpreter, whose NumPy is python3-numpy, rather than another one first on PATH.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the module")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    set(VF_PYTHON_MODULE ON)
    # The module is a shared object that links the static libraries. Their functions cannot be
    # interposed when they end up in an executable, so -fPIC must not stop the compiler from
    # inlining them (GCC assumes interposition under -fPIC otherwise).
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    add_compile_options(-fno-semantic-interposition)
    message(STATUS "volflow: Python module for ${Python3_EXECUTABLE} (pybind11 ${pybind11_VERSION})")
  else()
    message(STATUS "volflow: no Python module (needs pybind11-dev and python3-dev)")
  endif()
endif()
