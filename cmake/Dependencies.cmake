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

if(VF_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(VF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
