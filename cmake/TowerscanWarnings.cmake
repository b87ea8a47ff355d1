# Warnings as errors on our own targets only; third-party headers come in as SYSTEM.
function(towerscan_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Werror)
endfunction()
