#include "mssfem/experiments/results/runtime_info.hpp"

#include <dlfcn.h>

#include <filesystem>

namespace mssfem::experiments {

std::string blas_library() {
  void* sym = ::dlsym(RTLD_DEFAULT, "dgemm_");
  if (!sym) return "no BLAS loaded";
  Dl_info info{};
  if (::dladdr(sym, &info) == 0 || !info.dli_fname) return "unknown";
  std::error_code ec;
  const auto real = std::filesystem::canonical(info.dli_fname, ec);
  return ec ? std::string(info.dli_fname) : real.string();
}

}  // namespace mssfem::experiments
