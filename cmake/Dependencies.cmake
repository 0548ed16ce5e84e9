# Every dependency is a Debian package; nothing is downloaded at build time.
find_package(Threads REQUIRED)
find_package(TBB REQUIRED COMPONENTS tbb)
find_package(embree 3.13 REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(pugixml REQUIRED)
find_package(ZLIB REQUIRED)

# Debian's OpenImageIO CMake config references files of other packages; pkg-config is reliable.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

# Open MPI (libopenmpi-dev) for the distributed runtime; everything else builds without it.
find_package(MPI COMPONENTS CXX QUIET)
option(VF_MPI "Build the MPI runtime of the distributed renderer (needs MPI)" ${MPI_CXX_FOUND})
if(VF_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "VF_MPI is ON but no MPI was found (install libopenmpi-dev)")
endif()
if(VF_MPI)
  find_program(VF_MPIEXEC NAMES mpirun mpiexec REQUIRED)
endif()

if(VF_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(VF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
