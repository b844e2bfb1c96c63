// Internal checks run before CGAL's readers (see surface_io.cpp).
#pragma once
#include <string>

namespace mssfem::mesh::detail {
// Refuses (InputError naming `where` and the record) any OFF file CGAL 5.5 would read with
// undefined behaviour or an unbounded allocation. `size` is the file size in bytes.
void check_off(const std::string& path, unsigned long long size, const std::string& where);
// The same for PLY (ply_check.cpp).
void check_ply(const std::string& path, unsigned long long size, const std::string& where);
}  // namespace mssfem::mesh::detail
