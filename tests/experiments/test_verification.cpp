// The verification battery's problems and the facts the study relies on: the manufactured
// body force, the FEM patch tests, Q1's order of convergence, the twist load, mesh refusal.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "mssfem/registry/model_list.hpp"
#include "mssfem/experiments/drivers/verification.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::experiments {
namespace {

// Stress of the exact field by central differences of u (step h), Voigt-free 3x3.
Eigen::Matrix3d fd_stress(const ManufacturedSolution& s, const Eigen::Vector3d& x, double h) {
  Eigen::Matrix3d G;  // G(i, j) = du_i / dx_j
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(j);
    G.col(j) = (s.displacement(x + e) - s.displacement(x - e)) / (2 * h);
  }
  const double E = s.material.E, nu = s.material.nu;
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  const Eigen::Matrix3d eps = 0.5 * (G + G.transpose());
  return lambda * eps.trace() * Eigen::Matrix3d::Identity() + 2 * mu * eps;
}

TEST(Verification, ManufacturedBodyForceBalancesTheFiniteDifferenceStress) {
  const ManufacturedSolution s;
  const double h = 1e-4;
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(0.3, 0.6, 0.2), Eigen::Vector3d(0.9, 0.1, 0.7),
                                   Eigen::Vector3d(0.5, 0.5, 0.5)}) {
    Eigen::Vector3d div = Eigen::Vector3d::Zero();  // div sigma by central differences
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(j);
      div += (fd_stress(s, x + e, h) - fd_stress(s, x - e, h)).col(j) / (2 * h);
    }
    const Eigen::Vector3d b = s.body_force(x);
    // Truncation O(h^2 |u'''|) ~ 1e-8 relative, round-off ~ eps |sigma| / h^2 ~ 1e-8.
    EXPECT_LT((b + div).norm(), 1e-5 * b.norm()) << x.transpose();
  }
}

TEST(Verification, FemFormulationsPassTheDistortedPatchTest) {
  for (const std::string& m : {std::string("fem-q1"), std::string("fem-q1-bbar"),
                               std::string("fem-q1i"), std::string("fem-q2")}) {
    ASSERT_TRUE(registry::model_registry().at(m).passes_patch_test) << m;
    for (int state = 0; state < 6; ++state) {
      const mesh::Problem p = patch_problem(PatchKind::distorted, state);
      const Eigen::MatrixX3d u = registry::model_registry().solve_linear(m, p, {}).u;
      const Eigen::Matrix3d eps = patch_strain(state);
      double err = 0, scale = 0;
      for (int n = 0; n < p.mesh.num_nodes(); ++n) {
        const Eigen::Vector3d exact = eps * p.mesh.nodes.row(n).transpose();
        err = std::max(err, (u.row(n).transpose() - exact).norm());
        scale = std::max(scale, exact.norm());
      }
      EXPECT_LT(err, 1e-10 * scale) << m << " " << strain_name(state);
    }
  }
}

TEST(Verification, TrilinearFemConvergesAtSecondOrderOnTheManufacturedSolution) {
  const ManufacturedSolution s;
  double e[2];
  const int grids[2] = {8, 16};
  for (int g = 0; g < 2; ++g) {
    const mesh::Problem p = manufactured_problem(s, grids[g]);
    const Eigen::MatrixX3d u = registry::model_registry().solve_linear("fem-q1", p, {}).u;
    double err = 0, scale = 0;
    for (int n = 0; n < p.mesh.num_nodes(); ++n) {
      const Eigen::Vector3d exact = s.displacement(p.mesh.nodes.row(n).transpose());
      err = std::max(err, (u.row(n).transpose() - exact).norm());
      scale = std::max(scale, exact.norm());
    }
    e[g] = err / scale;
  }
  const double order = std::log2(e[0] / e[1]);
  EXPECT_NEAR(order, 2.0, 0.2) << "max-norm errors " << e[0] << ", " << e[1];
}

TEST(Verification, TwistLoadIsAPureUnitMomentOnEveryShape) {
  for (MhShape shape : {MhShape::rectangular, MhShape::parallelogram, MhShape::cubic}) {
    const mesh::Problem p = macneal_harder_problem(shape, MhLoad::twist);
    const Eigen::MatrixX3d f = mesh::consistent_nodal_loads(p);
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    const std::vector<int>& tip = p.set("tip").nodes;
    for (int n : tip) centre += p.mesh.nodes.row(n).transpose();
    centre /= static_cast<double>(tip.size());
    Eigen::Vector3d F = Eigen::Vector3d::Zero(), M = Eigen::Vector3d::Zero();
    for (int n : tip) {
      F += f.row(n).transpose();
      M += (p.mesh.nodes.row(n).transpose() - centre).cross(f.row(n).transpose());
    }
    EXPECT_LT(F.norm(), 1e-12) << mh_shape_name(shape);
    EXPECT_NEAR(M(0), 1.0, 1e-12) << mh_shape_name(shape);
    EXPECT_LT(std::abs(M(1)) + std::abs(M(2)), 1e-12) << mh_shape_name(shape);
  }
}

TEST(Verification, BoxBrickModelsRefuseMappedMeshesNamingTheBrick) {
  const mesh::Problem cook = cook_problem(2);
  for (const auto& e : registry::model_registry().entries()) {
    EXPECT_EQ(models::accepts(e, cook.mesh), !e.box_bricks_only) << e.name;
    EXPECT_TRUE(models::accepts(e, patch_problem(PatchKind::boxes, 0).mesh)) << e.name;
  }
  try {
    registry::model_registry().solve_linear("baudet", cook, {});
    FAIL() << "baudet accepted a mapped mesh";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("model 'baudet' takes axis-aligned box bricks only"), std::string::npos)
        << what;
    EXPECT_NE(what.find("brick 0"), std::string::npos) << what;
  }
  // The same box-only model on the MacNeal-Harder cubes (box bricks) runs.
  const mesh::Problem cubes = macneal_harder_problem(MhShape::cubic, MhLoad::extension);
  const Eigen::MatrixX3d u = registry::model_registry().solve_linear("springs-volume", cubes, {}).u;
  EXPECT_NEAR(mh_tip_value(cubes, MhLoad::extension, u) / mh_theory(MhLoad::extension), 1.0, 0.01);
}

}  // namespace
}  // namespace mssfem::experiments

namespace mssfem::experiments {
namespace {

TEST(Verification, FiniteStrainCookMembraneMatchesTheDealIIGallery) {
  // The gallery's tip displacement at 16 elements per edge, to 0.5 % (its values are rounded
  // to 0.01 mm, 0.04 %): 14.49 mm (Q1) and 14.73 mm (Q2).
  fem_reference::FemOptions fo;
  fo.direct_max_dofs = 300000;
  fem_reference::FiniteStrainOptions fs;
  fs.law = materials::HyperelasticLaw::decoupled_neo_hookean;
  Eigen::MatrixX3d point(1, 3);
  point.row(0) = kCookGalleryPoint.transpose();
  const mesh::Problem p = cook_finite_strain_problem(16);
  for (int degree : {1, 2}) {
    fo.degree = degree;
    const double v =
        1e3 * fem_reference::solve_fem_finite_strain(p, fo, fs, point).fem.u_at_points(0, 1);
    const double gallery = degree == 1 ? kCookGalleryQ1[3] : kCookGalleryQ2[3];
    EXPECT_NEAR(v / gallery, 1.0, 5e-3) << "Q" << degree << ": " << v << " mm";
  }
}

}  // namespace
}  // namespace mssfem::experiments
