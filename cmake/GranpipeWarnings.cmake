# granpipe_warnings(TARGET): the warning set every granpipe target builds with.
function(granpipe_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
endfunction()
