# granpipe_warnings(TARGET): the warning set every granpipe target builds with.
# -Wno-restrict: GCC 12 reports false positives inside std::string concatenation at -O2/-O3
# (GCC bug 105329); nothing of ours is involved. -Wno-missing-field-initializers: specs are
# aggregates initialised by their leading fields on purpose (unit, doc default to empty).
function(granpipe_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter
    -Wno-missing-field-initializers $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
endfunction()
