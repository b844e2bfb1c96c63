# Project-wide warning and sanitizer settings, applied through one interface target.
add_library(mssfem_options INTERFACE)
add_library(mssfem::options ALIAS mssfem_options)
# -Wno-restrict: GCC 12 false positives in std::string concatenation at -O2 (GCC PR 105329).
target_compile_options(mssfem_options INTERFACE -Wall -Wextra -Wpedantic -Wno-restrict)
if(MSSFEM_WERROR)
  target_compile_options(mssfem_options INTERFACE -Werror)
endif()
if(MSSFEM_SANITIZE)
  target_compile_options(mssfem_options INTERFACE -fsanitize=address,undefined
                                                  -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(mssfem_options INTERFACE -fsanitize=address,undefined)
endif()
