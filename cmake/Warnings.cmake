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
endif()

# Common settings for every volflow target.
function(vf_target_defaults target)
  target_link_libraries(${target} PRIVATE vf_warnings vf_sanitizers)
endfunction()
