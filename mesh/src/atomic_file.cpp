#include "mssfem/mesh/atomic_file.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace mssfem {
namespace {
std::string temporary_name(const std::string& path) {
  const std::filesystem::path p(path);
  // Keep the extension last so writers that dispatch on it (VTK) still see it.
  return (p.parent_path() / ("." + p.stem().string() + ".tmp" + std::to_string(::getpid()) +
                             p.extension().string()))
      .string();
}
}  // namespace

void write_atomically_to_path(const std::string& path,
                              const std::function<void(const std::string&)>& write) {
  const std::string tmp = temporary_name(path);
  try {
    write(tmp);
    std::filesystem::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  write_atomically_to_path(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot open '" + tmp + "' for writing");
    write(out);
    out.flush();
    if (!out) throw std::runtime_error("failed writing '" + path + "'");
  });
}

}  // namespace mssfem
