# Warnings as errors on our own targets only; third-party headers come in as SYSTEM.
function(towerscan_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Werror)
  if(TOWERSCAN_SANITIZE)
    # GCC 12's flow analysis under ASan flags libstdc++ internals (std::optional<std::string>,
    # std::regex) as maybe uninitialized; the Release build keeps the warning as an error.
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
endfunction()
