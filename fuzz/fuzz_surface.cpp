// libFuzzer target: mesh::read_surface. The first byte picks the format (.off/.stl/.obj/.ply),
// the rest is written to a temporary file of that extension. Every input must be read into a
// consistent surface or refused with InputError.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/surface.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const ext[] = {".off", ".stl", ".obj", ".ply"};
  const std::string path =
      "/tmp/mssfem_fuzz_surface_" + std::to_string(::getpid()) + ext[data[0] % 4];
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data + 1, 1, size - 1, f);
    std::fclose(f);
  } else {
    return 0;
  }
  try {
    const mssfem::mesh::TriangleSurface s = mssfem::mesh::read_surface(path);
    if (!s.vertices.allFinite() || s.triangles.rows() < 1) __builtin_trap();
    for (Eigen::Index t = 0; t < s.triangles.rows(); ++t)
      for (int c = 0; c < 3; ++c)
        if (s.triangles(t, c) < 0 || s.triangles(t, c) >= s.vertices.rows()) __builtin_trap();
    (void)mssfem::mesh::analyse(s);
  } catch (const mssfem::InputError&) {
  }
  std::remove(path.c_str());
  return 0;
}
