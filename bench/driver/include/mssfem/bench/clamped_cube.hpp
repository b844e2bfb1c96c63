#pragma once
// The bench's clamped cube, shared by the scaling section and the distributed job
// (bench/distributed/), so that both solve the same problem.
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/problem.hpp"

namespace mssfem::bench {

/// The unit cube in N^3 bricks, base (z = 0) clamped, a +x traction of resultant 1 N on the top
/// (z = 1); E = 1000 Pa, nu = 0.3, no density.
inline mesh::Problem clamped_cube(int N) {
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(
      mesh::box_grid(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {N, N, N}));
  p.material = {1000.0, 0.3, 0.0};
  p.sets["base"] = mesh::faces_on_plane(p.mesh, 2, 0.0);
  p.sets["top"] = mesh::faces_on_plane(p.mesh, 2, 1.0);
  p.dirichlet.push_back({"base", {true, true, true}, Eigen::Vector3d::Zero()});
  p.tractions.push_back({"top", mesh::traction_for_resultant(p, "top", {1.0, 0, 0})});
  return p;
}

}  // namespace mssfem::bench
