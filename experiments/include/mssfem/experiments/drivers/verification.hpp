#pragma once
// The element-technology verification battery, beyond the paper: patch tests, a manufactured
// solution's order of convergence, MacNeal and Harder's straight cantilever (Finite Elem. Anal.
// Des. 1, 1985) and Cook's membrane. The problems are plain mesh::Problem descriptions (mapped
// and structured brick grids, field loads); the study `verification` solves them with every
// registered model that accepts the mesh.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/mesh/problem.hpp"

namespace mssfem::experiments {

/// Every model is solved in its linear (infinitesimal) response about the rest configuration
/// (models::Registry::solve_linear): the battery judges the discretisation, not its geometric
/// nonlinearity, and the results scale with the loads.
inline constexpr double kPatchStrain = 1e-3;  ///< size of the imposed homogeneous strains

// ---- Manufactured solution -------------------------------------------------------------------

/// u_i(x) = A prod_d sin(k_id x_d + phi_id) on the unit cube: smooth, every strain component
/// non-zero, non-zero boundary values.
struct ManufacturedSolution {
  double amplitude = 1e-3;  ///< A, metres
  mesh::Material material{1000.0, 0.3, 0.0};
  Eigen::Vector3d displacement(const Eigen::Vector3d& x) const;
  /// The body force b = -div sigma(u) = -((lambda + mu) grad div u + mu laplace u), N/m^3,
  /// that makes u exact in linear elasticity.
  Eigen::Vector3d body_force(const Eigen::Vector3d& x) const;
  /// Second derivatives d^2 u_i / dx_j dx_l, [i](j, l).
  std::array<Eigen::Matrix3d, 3> hessians(const Eigen::Vector3d& x) const;
};

/// The unit cube in n^3 bricks, u = exact on every boundary face, the body force inside.
mesh::Problem manufactured_problem(const ManufacturedSolution& s, int n);

// ---- Patch tests -----------------------------------------------------------------------------

enum class PatchKind {
  boxes,     ///< 2x2x2 axis-aligned bricks of unequal sizes (planes x = 0.4, y = 0.55, z = 0.35)
  distorted  ///< 2x2x2 bricks of the unit cube, the interior node moved to (0.41, 0.58, 0.37)
};
std::string patch_name(PatchKind k);  ///< "boxes", "distorted"

/// The homogeneous strain state `state` (Voigt xx, yy, zz, xy, yz, zx; engineering shear) of
/// size kPatchStrain: u = eps X.
Eigen::Matrix3d patch_strain(int state);
std::string strain_name(int state);  ///< "xx", "yy", "zz", "xy", "yz", "zx"

/// The unit-cube patch, u = eps X imposed on every boundary node, no load: the interior node
/// must follow the linear field.
mesh::Problem patch_problem(PatchKind k, int state);

// ---- MacNeal-Harder straight cantilever -----------------------------------------------------

enum class MhShape {
  rectangular,    ///< 6x1x1 bricks of 1 x 0.2 x 0.1
  trapezoidal,    ///< inner faces inclined at +-45 degrees in the x-y plane, alternating
  parallelogram,  ///< every cross face (the ends too) inclined at 45 degrees
  cubic           ///< rectangular, 60x2x1 cubes of 0.1: a mesh the box spring bricks accept
};
enum class MhLoad { extension, in_plane_shear, out_of_plane_shear, twist };
std::string mh_shape_name(MhShape s);
std::string mh_load_name(MhLoad l);
/// The published theoretical tip values: 3.0e-5, 0.1081, 0.4321 (m) and 0.03208 (rad).
double mh_theory(MhLoad l);

/// 6.0 x 0.2 x 0.1, E = 1.0e7, nu = 0.30, x = 0 end ("s1=0") clamped, a unit tip load on the
/// x = 6 end ("s1=1") as a uniform traction (extension, shears) or, for twist, the linear shear
/// traction t = c (0, -(z' - beta x'), y' - alpha x') about the tip face's centroid (x', y', z'
/// the offsets from it; alpha, beta zero on a face normal to x and chosen on a skewed face so
/// that the moments about y and z vanish), c giving a unit moment about x.
mesh::Problem macneal_harder_problem(MhShape s, MhLoad l);
/// The tip quantity: mean tip displacement along the load (m), or for twist the tip face's
/// least-squares rotation about x, sum (y' u_z - z' u_y) / sum (y'^2 + z'^2) (rad), per unit
/// load.
double mh_tip_value(const mesh::Problem& p, MhLoad l, const Eigen::MatrixX3d& u);

// ---- Cook's membrane -------------------------------------------------------------------------

/// Corners (0,0), (48,44), (48,60), (0,44), thickness 1, n x n x 1 bricks, E = 1, nu = 1/3,
/// x = 0 edge ("s1=0") clamped, unit total shear (+y) on the x = 48 edge ("s1=1").
mesh::Problem cook_problem(int n);
/// Mean u_y of the nodes at (48, 60, z) per unit load.
double cook_corner_value(const mesh::Problem& p, const Eigen::MatrixX3d& u);
/// The published plane-stress value of the corner displacement, 23.96 (the 3D slab differs a
/// little; the study's converged reference is computed on the slab).
inline constexpr double kCookPublished = 23.96;

/// Cook's membrane at finite strain as in the deal.II code gallery's "Quasi-static finite-strain
/// compressible elasticity": the same corners in mm (scaled to m), thickness 1 mm with one
/// brick through it, n x n x 1 bricks, mu = 422.5 kPa, nu = 0.3 (decoupled neo-Hookean),
/// x = 0 clamped, u_z = 0 on both z faces (plane strain), dead traction 62.5 kPa (+y) on the
/// x = 48 mm face (1 N in total).
mesh::Problem cook_finite_strain_problem(int n);
/// The gallery's evaluation point (48, 52, 1) mm, the middle of the loaded edge (Miehe 1994,
/// Fig. 5), and its README's u_y (mm) there for 2 to 64 elements per edge, Q1 and Q2 (the
/// table since the gallery's 2021 revision, which moved the point and made the 3D plane-strain
/// case the default).
inline const Eigen::Vector3d kCookGalleryPoint(48e-3, 52e-3, 1e-3);
inline constexpr int kCookGallerySides[] = {2, 4, 8, 16, 32, 64};
inline constexpr double kCookGalleryQ1[] = {8.638, 12.07, 13.86, 14.49, 14.67, 14.72};
inline constexpr double kCookGalleryQ2[] = {14.30, 14.65, 14.71, 14.73, 14.74, 14.74};

// ---- The study --------------------------------------------------------------------------------

/// verification.csv (case,model,mesh,quantity,value,reference,ratio,note), verification.md and
/// verification.json in o.out. `quick` (a smoke test): manufactured grids 4 and 8, Cook 2 to 8,
/// the references a single Q2 solve on the coarse mesh (not converged).
void run_verification(const CommonOptions& o);

}  // namespace mssfem::experiments
