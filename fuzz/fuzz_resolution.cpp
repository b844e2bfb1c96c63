// libFuzzer target: mesh::parse_resolution ("NXxNYxNZ" from the command line and parameter
// files) followed by box_grid for small results.
#include <cstddef>
#include <cstdint>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const mssfem::mesh::Resolution r = mssfem::mesh::parse_resolution(text);
    for (int d : r)
      if (d < 1) __builtin_trap();
    if (r[0] <= 16 && r[1] <= 16 && r[2] <= 16)
      (void)mssfem::mesh::box_grid({0, 0, 0}, {1, 1, 1}, r);
  } catch (const mssfem::InputError&) {
  }
  return 0;
}
