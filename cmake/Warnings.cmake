add_library(vf_warnings INTERFACE)
target_compile_options(vf_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(VF_WERROR)
  target_compile_options(vf_warnings INTERFACE -Werror)
endif()

add_library(vf_sanitizers INTERFACE)
if(VF_SANITIZE)
  target_compile_options(vf_sanitizers INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                 -fno-sanitize-recover=undefined)
  target_link_options(vf_sanitizers INTERFACE -fsanitize=address,undefined)
endif()
if(VF_TSAN)
  target_compile_options(vf_sanitizers INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(vf_sanitizers INTERFACE -fsanitize=thread)
endif()

# Common settings for every volflow target.
function(vf_target_defaults target)
  target_link_libraries(${target} PRIVATE vf_warnings vf_sanitizers)
endfunction()
