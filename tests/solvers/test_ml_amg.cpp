// The ML-AMG solver of the large static solves reads the symmetric part of the reduced tangent
// the static solver shares with it (no stored copy): its CG must solve (A + A^T)/2 x = b, with
// A's current values after they are overwritten in place.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "mssfem/solvers/ml_amg.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/reduced.hpp"

using namespace mssfem;

namespace {
struct Clamped {
  std::unique_ptr<mss::MassSpringModel> model;
  std::unique_ptr<mss::ReducedSystem> rs;
  Eigen::MatrixX3d free_positions;
};

Clamped clamped_block(int nx, int ny, int nz) {
  Clamped c;
  const mesh::HexMesh m = mesh::build_hex_mesh(
      mesh::box_grid(Eigen::Vector3d::Zero(), Eigen::Vector3d(nx, ny, nz), {nx, ny, nz}));
  c.model = mss::make_model(m, mesh::Material{1000.0, 0.3, 1.0});
  std::vector<int> fixed, free;
  for (int n = 0; n < m.num_nodes(); ++n)
    for (int d = 0; d < 3; ++d) (m.nodes(n, 2) == 0.0 ? fixed : free).push_back(3 * n + d);
  c.rs = std::make_unique<mss::ReducedSystem>(c.model->num_dofs(), fixed);
  c.free_positions.resize(static_cast<Eigen::Index>(free.size()), 3);
  for (size_t i = 0; i < free.size(); ++i)
    c.free_positions.row(static_cast<Eigen::Index>(i)) = m.nodes.row(free[i] / 3);
  return c;
}

Eigen::VectorXd deformed(const mss::MassSpringModel& model, double amplitude, double phase) {
  Eigen::VectorXd x = model.rest_positions();
  for (Eigen::Index i = 0; i < x.size(); ++i)
    x[i] += amplitude * std::sin(phase * static_cast<double>(i));
  return x;
}
}  // namespace

TEST(MlAmg, CgSolvesTheSymmetricPartOfSharedRowsWithTheirCurrentValues) {
  Clamped c = clamped_block(10, 10, 10);  // 3,630 DOFs: a two-level hierarchy
  auto rows = std::make_shared<mss::RowMajorMatrix>();
  c.rs->extract_ff_rows_into(c.model->tangent(deformed(*c.model, 0.05, 1.3)), *rows);
  const mss::SparseMatrix A = *rows;
  ASSERT_GT((A - mss::SparseMatrix(A.transpose())).norm(), 1e-6 * A.norm());  // unsymmetric
  const double rtol = 1e-10;
  auto amg = solvers::make_ml_amg_cg(c.free_positions, rtol, 500, /*lean_nonzeros=*/0);
  amg->factor_symmetric_part(rows);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(rows->rows(), -1.0, 2.0);
  // CG stops at |b - S x| <= rtol |b| in its recurrence; the true residual agrees to round-off.
  const Eigen::VectorXd x = amg->solve(b);
  EXPECT_LT((b - mss::symmetric_part(*rows) * x).norm(), 1e-8 * b.norm());
  const int its = amg->last_iterations();
  EXPECT_GT(its, 0);
  // Its hierarchy is the one built from a stored copy of the symmetric part (the rows ML reads
  // are that part's): the same iterations and, up to the summation order, the same solution.
  auto copy = solvers::make_ml_amg_cg(c.free_positions, rtol, 500);
  copy->factor(mss::symmetric_part(A));
  EXPECT_LT((copy->solve(b) - x).norm(), 1e-9 * x.norm());
  EXPECT_EQ(copy->last_iterations(), its);
  // Below the default lean_nonzeros (a small matrix), factor_symmetric_part stores that copy.
  auto small = solvers::make_ml_amg_cg(c.free_positions, rtol, 500);
  ASSERT_LT(rows->nonZeros(), solvers::kMlLeanNonzeros);
  small->factor_symmetric_part(rows);
  EXPECT_LT((small->solve(b) - x).norm(), 1e-9 * x.norm());
  // Overwritten in place (another deformation): the solve uses the new symmetric part.
  ASSERT_TRUE(c.rs->extract_ff_rows_into(c.model->tangent(deformed(*c.model, 0.08, 0.7)), *rows));
  const mss::SparseMatrix S2 = mss::symmetric_part(*rows);
  ASSERT_GT((S2 - mss::symmetric_part(A)).norm(), 1e-3 * S2.norm());
  const Eigen::VectorXd x2 = amg->solve(b);
  EXPECT_LT((b - S2 * x2).norm(), 1e-8 * b.norm());
  // The same as factoring a stored copy of that symmetric part.
  auto stored = solvers::make_ml_amg_cg(c.free_positions, rtol, 500);
  stored->factor(S2);
  EXPECT_LT((stored->solve(b) - x2).norm(), 1e-7 * x2.norm());
}
