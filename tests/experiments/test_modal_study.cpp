// The modal study's shape analysis (families, spurious fields, degenerate pairs, matching), the
// registry's modal analyses (Rayleigh-Ritz bound, mass kinds, bad input) and a quick study run.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/registry/model_list.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/solvers/modal.hpp"

namespace mssfem::experiments {
namespace {

using Field = std::function<Eigen::Vector3d(const Eigen::Vector3d& x, const Eigen::Vector3i& l)>;

// A nodal field on the cantilever grid from the rest position and the lattice index.
Eigen::VectorXd field(const mesh::HexMesh& m, const Field& f) {
  Eigen::VectorXd u(3 * m.num_nodes());
  for (int b = 0; b < m.num_bricks(); ++b)
    for (int a = 0; a < 8; ++a) {
      const int n = m.bricks(b, a);
      const Eigen::Vector3i l = m.ijk.row(b).transpose() + Eigen::Vector3i(a & 1, (a >> 1) & 1, (a >> 2) & 1);
      u.segment<3>(3 * n) = f(m.nodes.row(n).transpose(), l);
    }
  return u;
}

double alt(int s) { return s % 2 == 0 ? 1.0 : -1.0; }

TEST(ModalStudy, BeamModeFamiliesAndSpuriousFields) {
  const mesh::Problem p = modal_cantilever({8, 2, 2}, 1000, 0.3);
  const auto& m = p.mesh;
  auto bend_y = [](const Eigen::Vector3d& x, const Eigen::Vector3i&) -> Eigen::Vector3d {
    return Eigen::Vector3d(-0.05 * (x.y() - 0.05) * 2 * x.x(), x.x() * x.x(), 0);
  };
  auto bend_z = [](const Eigen::Vector3d& x, const Eigen::Vector3i&) -> Eigen::Vector3d {
    return Eigen::Vector3d(0, 0, x.x() * x.x());
  };
  auto axial = [](const Eigen::Vector3d& x, const Eigen::Vector3i&) -> Eigen::Vector3d {
    return Eigen::Vector3d(std::sin(x.x()), 0, 0);
  };
  auto torsion = [](const Eigen::Vector3d& x, const Eigen::Vector3i&) -> Eigen::Vector3d {
    return Eigen::Vector3d(0, -(x.z() - 0.05) * x.x(), (x.y() - 0.05) * x.x());
  };
  EXPECT_EQ(mode_family(m, field(m, bend_y)), "bending-y");
  EXPECT_EQ(mode_family(m, field(m, bend_z)), "bending-z");
  EXPECT_EQ(mode_family(m, field(m, axial)), "axial");
  EXPECT_EQ(mode_family(m, field(m, torsion)), "torsion");
  // The bricks' twist patterns and an hourglass pattern, modulated by a smooth envelope.
  auto twist = [](const Eigen::Vector3d& x, const Eigen::Vector3i& l) -> Eigen::Vector3d {
    return Eigen::Vector3d(alt(l.y() + l.z()), 0.5 * alt(l.x() + l.z()), 0) * (0.2 + x.x());
  };
  auto hourglass = [](const Eigen::Vector3d& x, const Eigen::Vector3i& l) -> Eigen::Vector3d {
    return Eigen::Vector3d(alt(l.x() + l.y()), 0, alt(l.x() + l.y() + l.z())) * (0.2 + x.x());
  };
  EXPECT_EQ(spurious_field(m, field(m, twist)), "twist");
  EXPECT_EQ(spurious_field(m, field(m, hourglass)), "hourglass");
  EXPECT_EQ(spurious_field(m, field(m, bend_y)), "smooth");
  EXPECT_EQ(mode_family(m, field(m, twist)), "other");
}

TEST(ModalStudy, DegeneratePairIsAlignedAxisByAxis) {
  const mesh::Problem p = modal_cantilever({8, 2, 2}, 1000, 0.3);
  const auto& m = p.mesh;
  Eigen::MatrixXd pair(3 * m.num_nodes(), 2);
  pair.col(0) = field(m, [](const Eigen::Vector3d& x, const Eigen::Vector3i&) -> Eigen::Vector3d {
    return Eigen::Vector3d(0, x.x() * x.x(), 0);
  });
  pair.col(1) = field(m, [](const Eigen::Vector3d& x, const Eigen::Vector3i&) -> Eigen::Vector3d {
    return Eigen::Vector3d(0, 0, x.x() * x.x());
  });
  pair.col(1) *= pair.col(0).norm() / pair.col(1).norm();
  const double c = std::cos(0.5), s = std::sin(0.5);
  Eigen::MatrixXd mixed(pair.rows(), 2);
  mixed.col(0) = c * pair.col(0) + s * pair.col(1);
  mixed.col(1) = -s * pair.col(0) + c * pair.col(1);
  ASSERT_LT(mss::modal_assurance(mixed.col(0), pair.col(0)), 0.9);
  align_degenerate_modes(Eigen::Vector2d(3.0, 3.0 * (1 + 1e-9)), mixed);
  EXPECT_GT(mss::modal_assurance(mixed.col(0), pair.col(0)), 1 - 1e-12);  // y first
  EXPECT_GT(mss::modal_assurance(mixed.col(1), pair.col(1)), 1 - 1e-12);
  // Distinct frequencies are left alone.
  Eigen::MatrixXd apart = pair;
  apart.col(0) = c * pair.col(0) + s * pair.col(1);
  const Eigen::VectorXd before = apart.col(0);
  align_degenerate_modes(Eigen::Vector2d(3.0, 3.1), apart);
  EXPECT_EQ((apart.col(0) - before).norm(), 0.0);
  // Matching with single-mode clusters: the best column, and none below MAC 0.5.
  const std::vector<std::pair<int, int>> single = {{0, 1}, {1, 2}};
  EXPECT_EQ(best_match(pair.col(1), pair, single).ref_mode, 2);
  // Orthogonal columns of equal norm: MAC 0.41 / 0.59 -> the second ...
  EXPECT_EQ(best_match(pair.col(0) + 1.2 * pair.col(1), pair, single).ref_mode, 2);
  // ... and with an equal third part orthogonal to both, MAC 1/3 each: no match.
  Eigen::VectorXd w = field(m, [](const Eigen::Vector3d& x, const Eigen::Vector3i&) -> Eigen::Vector3d {
    return Eigen::Vector3d(x.x(), 0, 0);
  });
  w *= pair.col(0).norm() / w.norm();
  const ModeMatch none = best_match(pair.col(0) + pair.col(1) + w, pair, single);
  EXPECT_EQ(none.ref_mode, 0);
  EXPECT_NEAR(none.mac, 1.0 / 3.0, 1e-12);
  // As one degenerate cluster, the diagonal combination lies in the pair's span (MAC 1 with the
  // subspace, 1/2 with each mode); two such modes take the pair's modes in order.
  const std::vector<std::pair<int, int>> both = degenerate_clusters(Eigen::Vector2d(3.0, 3.0));
  ASSERT_EQ(both.size(), 1u);
  const Eigen::VectorXd diag = pair.col(0) + pair.col(1);
  EXPECT_NEAR(mss::modal_assurance(diag, pair.col(0)), 0.5, 1e-12);
  EXPECT_NEAR(subspace_mac(diag, pair, 0, 2), 1.0, 1e-12);
  Eigen::MatrixXd model(pair.rows(), 3);
  model << diag, pair.col(0) - pair.col(1), w;
  const auto mm = match_modes(Eigen::Vector3d(2.9, 3.2, 4.0), model, pair, both, 1e-3);
  EXPECT_EQ(mm[0].ref_mode, 1);
  EXPECT_EQ(mm[1].ref_mode, 2);
  EXPECT_NEAR(mm[1].mac, 1.0, 1e-12);
  EXPECT_EQ(mm[2].ref_mode, 0);  // orthogonal to the pair
  // A mode below zero_hz is a mechanism: no match whatever it resembles.
  EXPECT_EQ(match_modes(Eigen::Vector3d(1e-9, 3.2, 4.0), model, pair, both, 1e-3)[0].ref_mode, 0);
}

TEST(ModalStudy, ConsistentMassQ1BoundsQ2FromAbove) {
  // Rayleigh-Ritz on nested spaces: Q1 on a mesh is a subspace of Q2 on the same mesh, so
  // every eigenvalue of Q1 (consistent mass) lies above the same-index eigenvalue of Q2.
  const mesh::Problem p = modal_cantilever({8, 2, 2}, 1000, 0.3);
  const models::ModalRun q1 =
      registry::model_registry().modal("fem-q1", p, {}, models::MassKind::consistent, 12);
  const models::ModalRun q2 =
      registry::model_registry().modal("fem-q2", p, {}, models::MassKind::consistent, 12);
  const models::ModalRun q1i =
      registry::model_registry().modal("fem-q1i", p, {}, models::MassKind::consistent, 12);
  for (int j = 0; j < 12; ++j) {
    EXPECT_GT(q1.frequency_hz(j), q2.frequency_hz(j)) << j;
    // The incompatible modes enrich Q1 (the same space plus bubbles, condensed): lower again.
    EXPECT_LT(q1i.frequency_hz(j), q1.frequency_hz(j) * (1 + 1e-12)) << j;
  }
  // Lumped fem-q1 (Eigen Q1 stiffness) and consistent (deal.II) share the stiffness only.
  const models::ModalRun q1l = registry::model_registry().modal("fem-q1", p, {}, models::MassKind::lumped, 12);
  EXPECT_LT(q1l.frequency_hz(0), q1.frequency_hz(0));
}

TEST(ModalStudy, RegistryRefusesBadModalInput) {
  mesh::Problem p = modal_cantilever({4, 1, 1}, 1000, 0.3);
  try {
    registry::model_registry().modal("baudet", p, {}, models::MassKind::consistent, 4);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no consistent mass"), std::string::npos) << e.what();
  }
  // 4x1x1: 20 nodes, 16 free: 48 free DOFs.
  EXPECT_THROW(registry::model_registry().modal("springs-volume", p, {}, models::MassKind::lumped, 49),
               InputError);
  p.material.rho = 0;
  try {
    registry::model_registry().modal("fem-q1i", p, {}, models::MassKind::lumped, 4);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rho"), std::string::npos) << e.what();
  }
}

TEST(ModalStudy, QuickRunWritesConsistentResults) {
  CommonOptions o;
  o.quick = true;
  o.out = (std::filesystem::temp_directory_path() / "mssfem_modal_quick").string();
  std::filesystem::remove_all(o.out);
  o.models = {"baudet", "fem-q1", "fem-q1i"};
  run_modal(o);
  for (const char* f : {"modal.csv", "modal_reference.csv", "modal.md", "modal.json",
                        "modal_baudet_4x1x1.vtu", "modal_fem-q1-consistent_8x2x2.vtu",
                        "modal_fem-q1-lumped_8x2x2.vtu"})
    EXPECT_TRUE(std::filesystem::exists(o.out + "/" + f)) << f;
  std::ifstream in(o.out + "/modal.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["reference"]["converged"].get<bool>());
  EXPECT_EQ(j["reference"]["families"].size(), 12u);
  // The Baudet column one brick thick (4x1x1) carries zero-energy twist mechanisms
  // (model.md section 5): at least 3 zero-frequency spurious modes.
  bool checked = false;
  for (const auto& run : j["runs"]) {
    if (run["model"] == "baudet" && run["resolution"] == "4x1x1") {
      int zero = 0;
      for (const auto& [field, count] : run["spurious"].items())
        if (field.rfind("zero-", 0) == 0) zero += count.get<int>();
      EXPECT_GE(zero, 3);
      checked = true;
    }
    if (run["model"] == "fem-q1" && run["resolution"] == "8x2x2") {
      EXPECT_EQ(run["spurious"].size(), 0u) << run.dump();
    }
  }
  EXPECT_TRUE(checked);
  std::ifstream csv(o.out + "/modal.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "model,mass,resolution,mode,frequency_hz,frequency_ref_hz,frequency_error,mac,ref_mode,"
            "family");
  std::filesystem::remove_all(o.out);
}

}  // namespace
}  // namespace mssfem::experiments
