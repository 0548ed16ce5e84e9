add_library(vf_warnings INTERFACE)
target_compile_options(vf_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
# GCC 12 reports -Wrestrict inside libstdc++ for `"literal" + std::string` at -O2+ (GCC bug
# 105329), a false positive that would fail -Werror builds.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(vf_warnings INTERFACE -Wno-restrict)
endif()
if(VF_WERROR)
  target_compile_options(vf_warnings INTERFACE -Werror)
endif()

add_library(vf_sanitizers INTERFACE)
if(VF_SANITIZE)
  # -fno-sanitize=vptr: oneTBB's flow-graph tasks (Debian 2021.8) downcast in
  # graph_task::destruct_and_deallocate after the destructor ran, which UBSan's vptr check reports
  # inside TBB headers on every graph run; the other UB checks stay on.
  target_compile_options(vf_sanitizers INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr
                                                 -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(vf_sanitizers INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr)
endif()
if(VF_FUZZ)
  # libFuzzer's coverage instrumentation in every library the fuzz targets link, with ASan+UBSan
  # (vptr off for the same oneTBB reason as above).
  target_compile_options(vf_sanitizers INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                                 -fno-sanitize=vptr -fno-omit-frame-pointer
                                                 -fno-sanitize-recover=undefined)
  target_link_options(vf_sanitizers INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr)
endif()
if(VF_TSAN)
  target_compile_options(vf_sanitizers INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(vf_sanitizers INTERFACE -fsanitize=thread)
  # oneTBB's headers then report their task hand-overs through ITT, which tests/tsan/itt_tsan.cpp
  # turns into TSan's happens-before edges (Debian's libtbb is not built with TSan).
  target_compile_definitions(vf_sanitizers INTERFACE TBB_USE_PROFILING_TOOLS=2)
endif()

# Unity builds (CMAKE_UNITY_BUILD, on in the sanitizer presets) batch at most 8 files of one folder
# together: files of different folders reuse internal names (kInsideSlack in passes/raycast and
# passes/reference, vf::detail::PixelRect in passes/raycast and passes/bricks). The files listed
# here reuse a name of a file in their own folder and compile alone.
set(VF_UNITY_ALONE ${PROJECT_SOURCE_DIR}/datasets/nrrd.cpp ${PROJECT_SOURCE_DIR}/apps/bench_results.cpp
    ${PROJECT_SOURCE_DIR}/apps/cmd_info.cpp)
set(VF_UNITY_BATCH_FILES 8)

# Common settings for every volflow target.
function(vf_target_defaults target)
  target_link_libraries(${target} PRIVATE vf_warnings vf_sanitizers)
  if(NOT CMAKE_UNITY_BUILD)
    return()
  endif()
  set_property(TARGET ${target} PROPERTY UNITY_BUILD_MODE GROUP)
  get_target_property(sources ${target} SOURCES)
  list(SORT sources)
  set(previous "")
  set(count 0)
  foreach(source IN LISTS sources)
    get_filename_component(path ${source} ABSOLUTE)
    if(path IN_LIST VF_UNITY_ALONE OR NOT path MATCHES "\\.cpp$")
      continue()
    endif()
    get_filename_component(folder ${path} DIRECTORY)
    if(NOT folder STREQUAL previous)
      set(previous ${folder})
      set(count 0)
    endif()
    math(EXPR batch "${count} / ${VF_UNITY_BATCH_FILES}")
    math(EXPR count "${count} + 1")
    file(RELATIVE_PATH group ${PROJECT_SOURCE_DIR} ${folder})
    string(MAKE_C_IDENTIFIER "${group}_${batch}" group)
    set_property(SOURCE ${source} PROPERTY UNITY_GROUP ${group})
  endforeach()
endfunction()
