// libFuzzer target: mesh::parse_voxel_mask on arbitrary text. Any input must either parse into a
// consistent grid or throw InputError; anything else (crash, sanitizer report, other exception)
// is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const mssfem::mesh::VoxelGrid g = mssfem::mesh::parse_voxel_mask(text, "fuzz");
    const size_t cells =
        static_cast<size_t>(g.n[0]) * static_cast<size_t>(g.n[1]) * static_cast<size_t>(g.n[2]);
    if (g.on.size() != cells || g.count() < 1) __builtin_trap();
    // Small grids also go through the mesher.
    if (cells <= 4096) (void)mssfem::mesh::build_hex_mesh(g);
  } catch (const mssfem::InputError&) {
  }
  return 0;
}
