// Mode-shape analysis of the modal study (modal.hpp): degenerate clusters, beam mode families,
// the fields of spurious modes and MAC matching.
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mss/solvers/modal.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments {

mesh::Problem modal_cantilever(const mesh::Resolution& n, double E, double nu) {
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {0.4, 0.1, 0.1}, n));
  p.material = {E, nu, 1.0};
  p.sets["clamped_end"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  p.dirichlet.push_back({"clamped_end", {true, true, true}, Eigen::Vector3d::Zero()});
  return p;
}

CantileverStudyInputs cantilever_study_inputs(const CommonOptions& o) {
  CantileverStudyInputs in;
  in.E = o.E.value_or(1000.0);
  in.nu = o.nu.value_or(0.3);
  in.settings = o.model_settings;
  in.models = o.models.empty() ? registry::model_registry().names() : o.models;
  registry::check_models(in.models, "--model");
  in.resolutions = o.resolutions;
  if (in.resolutions.empty())
    in.resolutions =
        o.quick ? std::vector<mesh::Resolution>{{4, 1, 1}, {8, 2, 2}}
                : std::vector<mesh::Resolution>{{4, 1, 1}, {8, 2, 2}, {16, 4, 4}, {32, 8, 8}};
  return in;
}

std::string resolution_label(const mesh::Resolution& r) {
  return std::to_string(r[0]) + "x" + std::to_string(r[1]) + "x" + std::to_string(r[2]);
}

void align_degenerate_modes(const Eigen::VectorXd& f, Eigen::MatrixXd& shapes, double rel_gap) {
  for (const auto& [a, b] : degenerate_clusters(f, rel_gap)) {
    if (b - a < 2) continue;
    const Eigen::Index m = b - a;
    Eigen::MatrixXd Y(shapes.rows() / 3, m);  // the y components
    for (Eigen::Index n = 0; n < Y.rows(); ++n) Y.row(n) = shapes.block(3 * n + 1, a, 1, m);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Y.transpose() * Y);
    // Largest y content first; the rotation is orthogonal, so M-orthonormality is kept.
    const Eigen::MatrixXd Q = es.eigenvectors().rowwise().reverse();
    shapes.middleCols(a, m) = (shapes.middleCols(a, m) * Q).eval();
    for (Eigen::Index j = a; j < b; ++j) {
      Eigen::Index imax = 0;
      shapes.col(j).cwiseAbs().maxCoeff(&imax);
      if (shapes(imax, j) < 0) shapes.col(j) *= -1;
    }
  }
}

std::string mode_family(const mesh::HexMesh& mesh, const Eigen::VectorXd& u) {
  // Sections: the nodes of one plane x = const (keyed in nm).
  struct Section {
    Eigen::Vector3d sum_u = Eigen::Vector3d::Zero();
    Eigen::Vector2d sum_yz = Eigen::Vector2d::Zero();
    std::vector<int> nodes;
  };
  std::map<long long, Section> sections;
  for (int n = 0; n < mesh.num_nodes(); ++n) {
    Section& s = sections[std::llround(mesh.nodes(n, 0) * 1e9)];
    s.sum_u += u.segment<3>(3 * n);
    s.sum_yz += mesh.nodes.block<1, 2>(n, 1).transpose();
    s.nodes.push_back(n);
  }
  Eigen::Vector3d mean_part = Eigen::Vector3d::Zero();  // sum over nodes of section means^2
  double rotation = 0, total = u.squaredNorm();
  for (const auto& [x, s] : sections) {
    const double c = static_cast<double>(s.nodes.size());
    const Eigen::Vector3d mean = s.sum_u / c;
    mean_part += c * mean.cwiseProduct(mean);
    const Eigen::Vector2d centre = s.sum_yz / c;
    // Rotation about the section centre: the least-squares angle of (u_y, u_z) - mean.
    double num = 0, den = 0;
    for (int n : s.nodes) {
      const Eigen::Vector2d r = mesh.nodes.block<1, 2>(n, 1).transpose() - centre;
      const Eigen::Vector2d v = u.segment<2>(3 * n + 1) - mean.tail<2>();
      num += r.x() * v.y() - r.y() * v.x();
      den += r.squaredNorm();
    }
    if (den > 0) rotation += num * num / den;
  }
  if (!(total > 0)) return "other";
  const std::array<std::pair<double, const char*>, 4> parts = {{{mean_part.y(), "bending-y"},
                                                                {mean_part.z(), "bending-z"},
                                                                {mean_part.x(), "axial"},
                                                                {rotation, "torsion"}}};
  const auto best = std::max_element(parts.begin(), parts.end());
  return best->first > 0.5 * total ? best->second : "other";
}

std::string spurious_field(const mesh::HexMesh& mesh, const Eigen::VectorXd& u) {
  if (mesh.ijk.rows() != mesh.num_bricks() || mesh.num_bricks() == 0) return "unknown";
  std::vector<Eigen::Vector3i> lattice(static_cast<size_t>(mesh.num_nodes()));
  for (int b = 0; b < mesh.num_bricks(); ++b)
    for (int a = 0; a < 8; ++a)
      lattice[static_cast<size_t>(mesh.bricks(b, a))] =
          mesh.ijk.row(b).transpose() + Eigen::Vector3i(a & 1, (a >> 1) & 1, (a >> 2) & 1);
  // Sign patterns (-1)^(i+j), (-1)^(j+k), (-1)^(i+k), (-1)^(i+j+k): bit masks over (i, j, k).
  const std::array<int, 4> masks = {0b011, 0b110, 0b101, 0b111};
  auto sign = [&](int n, int mask) {
    const Eigen::Vector3i& l = lattice[static_cast<size_t>(n)];
    int s = 0;
    for (int d = 0; d < 3; ++d)
      if ((mask >> d) & 1) s += l(d);
    return (s % 2 == 0) ? 1.0 : -1.0;
  };
  // The energy of the demodulated field's brick means (a smooth envelope survives averaging
  // over a brick's 8 corners, an alternating one does not), against sum over corners |u|^2.
  double total = 0, twist = 0, hourglass = 0;
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    for (int a = 0; a < 8; ++a) total += u.segment<3>(3 * mesh.bricks(b, a)).squaredNorm();
    for (int c = 0; c < 3; ++c)
      for (int mask : masks) {
        double mean = 0;
        for (int a = 0; a < 8; ++a) {
          const int n = mesh.bricks(b, a);
          mean += u(3 * n + c) * sign(n, mask) / 8;
        }
        // The twist pattern of component c leaves out axis c: x (j+k), y (i+k), z (i+j).
        const bool is_twist = mask == (0b111 & ~(1 << c));
        (is_twist ? twist : hourglass) += 8 * mean * mean;
      }
  }
  if (!(total > 0)) return "smooth";
  if (twist > 0.5 * total) return "twist";
  if (hourglass > 0.5 * total) return "hourglass";
  return "smooth";
}

std::vector<std::pair<int, int>> degenerate_clusters(const Eigen::VectorXd& f, double rel_gap) {
  std::vector<std::pair<int, int>> out;
  const int k = static_cast<int>(f.size());
  for (int a = 0; a < k;) {
    int b = a + 1;
    while (b < k && std::abs(f(b) - f(a)) <= rel_gap * std::max(std::abs(f(a)), 1e-300)) ++b;
    out.emplace_back(a, b);
    a = b;
  }
  return out;
}

double subspace_mac(const Eigen::VectorXd& shape, const Eigen::MatrixXd& ref, int first, int last) {
  const double ss = shape.squaredNorm();
  if (!(ss > 0)) return 0;
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(ref.middleCols(first, last - first));
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(ref.rows(), last - first);
  return std::min(1.0, (Q.transpose() * shape).squaredNorm() / ss);
}

ModeMatch best_match(const Eigen::VectorXd& shape, const Eigen::MatrixXd& ref,
                     const std::vector<std::pair<int, int>>& clusters) {
  ModeMatch m;
  for (const auto& [a, b] : clusters) {
    const double mac = subspace_mac(shape, ref, a, b);
    if (mac > m.mac) {
      m.mac = mac;
      m.ref_mode = a + 1;
    }
  }
  if (m.mac < kMinMac) m.ref_mode = 0;
  return m;
}

std::vector<ModeMatch> match_modes(const Eigen::VectorXd& f, const Eigen::MatrixXd& shapes,
                                   const Eigen::MatrixXd& ref,
                                   const std::vector<std::pair<int, int>>& clusters,
                                   double zero_hz) {
  std::vector<ModeMatch> out(static_cast<size_t>(f.size()));
  std::map<int, int> taken;  // cluster first mode (1-based) -> modes assigned so far
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    if (f(i) < zero_hz) continue;
    ModeMatch m = best_match(shapes.col(i), ref, clusters);
    if (m.ref_mode > 0) {
      const auto c = std::find_if(clusters.begin(), clusters.end(),
                                  [&](const auto& ab) { return ab.first + 1 == m.ref_mode; });
      const int size = c->second - c->first;
      int& k = taken[m.ref_mode];
      if (k < size) {
        m.ref_mode += k;
      } else {
        double best = -1;
        for (int j = c->first; j < c->second; ++j) {
          const double mac = mss::modal_assurance(shapes.col(i), ref.col(j));
          if (mac > best) {
            best = mac;
            m.ref_mode = j + 1;
          }
        }
      }
      ++k;
    }
    out[static_cast<size_t>(i)] = m;
  }
  return out;
}

}  // namespace mssfem::experiments
