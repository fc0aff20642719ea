# mvnav_enable_warnings(target): project warnings as PRIVATE options, never exported.
function(mvnav_enable_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
      $<$<BOOL:${MVNAV_WERROR}>:-Werror>>)
endfunction()
