// Spring builders: Baudet bricks (eq. 8, 10; cube eq. 9), rectangles (eq. 3), Van Gelder
// triangles (eq. 1) and tetrahedra (model.md sections 2-5).
#include "mssfem/mss/forces/springs.hpp"

#include <Eigen/LU>
#include <cmath>
#include <iostream>
#include <sstream>
#include <unordered_map>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"

namespace mssfem::mss {
namespace {

/// Collects springs by node pair, merging duplicates by summing stiffness (model.md section 4:
/// "a spring shared by several bricks is one spring whose stiffness is the sum of theirs").
class SpringAccumulator {
 public:
  void add(int p, int q, double k, double rest) {
    if (p > q) std::swap(p, q);
    const auto key = (static_cast<unsigned long long>(p) << 32) | static_cast<unsigned>(q);
    auto [it, inserted] = index_.try_emplace(key, static_cast<int>(k_.size()));
    if (inserted) {
      p_.push_back(p);
      q_.push_back(q);
      k_.push_back(k);
      rest_.push_back(rest);
    } else {
      k_[static_cast<size_t>(it->second)] += k;
    }
  }
  SpringSet finish() const {
    SpringSet s;
    const auto n = static_cast<Eigen::Index>(k_.size());
    s.nodes.resize(n, 2);
    s.k.resize(n);
    s.rest_length.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto u = static_cast<size_t>(i);
      s.nodes(i, 0) = p_[u];
      s.nodes(i, 1) = q_[u];
      s.k(i) = k_[u];
      s.rest_length(i) = rest_[u];
    }
    return s;
  }

 private:
  std::unordered_map<unsigned long long, int> index_;
  std::vector<int> p_, q_;
  std::vector<double> k_, rest_;
};

std::string sizes_text(const Eigen::Vector3d& L) {
  std::ostringstream os;
  os << L.x() << " x " << L.y() << " x " << L.z() << " m";
  return os.str();
}

constexpr std::array<std::array<int, 2>, 12> kEdges = {{{0, 1},
                                                        {2, 3},
                                                        {4, 5},
                                                        {6, 7},
                                                        {0, 2},
                                                        {1, 3},
                                                        {4, 6},
                                                        {5, 7},
                                                        {0, 4},
                                                        {1, 5},
                                                        {2, 6},
                                                        {3, 7}}};
constexpr std::array<std::array<int, 2>, 4> kDiagonals = {{{0, 7}, {1, 6}, {2, 5}, {3, 4}}};

}  // namespace

Eigen::MatrixX3d embed_2d(const Eigen::MatrixX2d& nodes) {
  Eigen::MatrixX3d x = Eigen::MatrixX3d::Zero(nodes.rows(), 3);
  x.leftCols<2>() = nodes;
  return x;
}

RectMesh rect_grid(double lx, double ly, int nx, int ny) {
  if (!(lx > 0) || !(ly > 0) || nx < 1 || ny < 1) {
    throw InputError("rect_grid: sizes must be > 0 and counts >= 1 (got " + std::to_string(lx) +
                     " x " + std::to_string(ly) + ", " + std::to_string(nx) + " x " +
                     std::to_string(ny) + ")");
  }
  RectMesh m;
  m.nodes.resize((nx + 1) * (ny + 1), 2);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) m.nodes.row(i + (nx + 1) * j) << lx * i / nx, ly * j / ny;
  m.cells.resize(nx * ny, 4);
  m.sizes.resize(nx * ny, 2);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int c = i + nx * j, n0 = i + (nx + 1) * j;
      m.cells.row(c) << n0, n0 + 1, n0 + nx + 1, n0 + nx + 2;
      m.sizes.row(c) << lx / nx, ly / ny;
    }
  return m;
}

void validate_bricks(const mesh::HexMesh& mesh) {
  if (mesh.sizes.rows() == 0 && mesh.num_bricks() > 0)
    mesh::require_box_mesh(mesh, "a box-brick spring model");
  if (mesh.sizes.rows() != mesh.bricks.rows()) {
    throw InputError("mesh: " + std::to_string(mesh.sizes.rows()) + " brick sizes for " +
                     std::to_string(mesh.bricks.rows()) + " bricks");
  }
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    const Eigen::Vector3d L = mesh.sizes.row(b).transpose();
    for (int a = 0; a < 8; ++a) {
      const int n = mesh.bricks(b, a);
      if (n < 0 || n >= mesh.num_nodes()) {
        throw InputError("mesh: brick " + std::to_string(b) + " corner " + std::to_string(a) +
                         " refers to node " + std::to_string(n) + " outside [0, " +
                         std::to_string(mesh.num_nodes()) + ")");
      }
    }
    if (!L.allFinite() || !(L.minCoeff() > 0)) {
      throw InputError("mesh: brick " + std::to_string(b) + " is degenerate: sizes " +
                       sizes_text(L) + " must all be > 0");
    }
    const Eigen::Vector3d x0 = mesh.nodes.row(mesh.bricks(b, 0)).transpose();
    const double tol = 1e-9 * L.maxCoeff();
    for (int a = 1; a < 8; ++a) {
      const Eigen::Vector3d s = mesh::trilinear::corner_s(a);
      const Eigen::Vector3d d = mesh.nodes.row(mesh.bricks(b, a)).transpose() - x0;
      if (!d.allFinite() || (d - s.cwiseProduct(L)).cwiseAbs().maxCoeff() > tol) {
        throw InputError("mesh: brick " + std::to_string(b) + " is inverted or distorted: corner " +
                         std::to_string(a) + " is not at s * L from corner 0 (sizes " +
                         sizes_text(L) +
                         "); bricks must be axis-aligned at rest with corner a = "
                         "sx + 2 sy + 4 sz");
      }
    }
  }
}

BrickStiffness baudet_brick_stiffness(const Eigen::Vector3d& L, double E, double nu) {
  const double D = L.squaredNorm(), V = L.prod();
  BrickStiffness s;
  s.k_diag = E * D * D / (24 * (1 + nu) * V);  // eq. (8)
  for (int i = 0; i < 3; ++i) {
    const double li = L(i), lj = L((i + 1) % 3), lk = L((i + 2) % 3);
    // eq. (10): k_i = E (6 j^2 k^2 (1+nu) + (nu (j^2 + k^2) - i^2) D) / (24 (1+nu) V)
    s.k_edge(i) = E *
                  (6 * lj * lj * lk * lk * (1 + nu) + (nu * (lj * lj + lk * lk) - li * li) * D) /
                  (24 * (1 + nu) * V);
  }
  return s;
}

double baudet_max_edge_length(double j, double k, double nu) {
  // k_i > 0  <=>  t^2 + (1-nu) s t - (nu s^2 + 6 p (1+nu)) < 0 with t = i^2, s = j^2 + k^2,
  // p = j^2 k^2 (eq. 10 numerator, expanded).
  const double s = j * j + k * k, p = j * j * k * k;
  const double b = (1 - nu) * s, c = nu * s * s + 6 * p * (1 + nu);
  // c <= 0 (to round-off): no positive root t, so no size along i works.
  if (!(c > 1e-12 * (std::abs(nu) * s * s + 6 * p * (1 + nu)))) return 0;
  return std::sqrt((-b + std::sqrt(b * b + 4 * c)) / 2);
}

double baudet_min_nu(const Eigen::Vector3d& L) {
  const double D = L.squaredNorm();
  double nu_min = -1;
  for (int i = 0; i < 3; ++i) {
    const double t = L(i) * L(i), j2 = L((i + 1) % 3) * L((i + 1) % 3),
                 k2 = L((i + 2) % 3) * L((i + 2) % 3);
    // eq. (10) numerator: (6 j^2 k^2 - t D) + nu (6 j^2 k^2 + (j^2 + k^2) D)
    nu_min = std::max(nu_min, (t * D - 6 * j2 * k2) / (6 * j2 * k2 + (j2 + k2) * D));
  }
  return nu_min;
}

SpringSet brick_pair_springs(const mesh::HexMesh& mesh,
                             const std::vector<std::array<int, 2>>& pairs,
                             const std::function<double(int brick, int pair)>& k) {
  SpringAccumulator acc;
  for (int b = 0; b < mesh.num_bricks(); ++b)
    for (size_t i = 0; i < pairs.size(); ++i) {
      const int p = mesh.bricks(b, pairs[i][0]), q = mesh.bricks(b, pairs[i][1]);
      acc.add(p, q, k(b, static_cast<int>(i)), (mesh.nodes.row(q) - mesh.nodes.row(p)).norm());
    }
  return acc.finish();
}

std::array<BrickSpring, 16> baudet_brick_springs(const mesh::HexMesh& mesh, int b, double E,
                                                 double nu, NegativeStiffness policy) {
  static const char* kAxis = "xyz";
  const Eigen::Vector3d L = mesh.sizes.row(b).transpose();
  const BrickStiffness st = baudet_brick_stiffness(L, E, nu);
  for (int i = 0; i < 3; ++i) {
    if (st.k_edge(i) > 0) continue;
    std::ostringstream os;
    const double a_max = baudet_max_edge_length(L((i + 1) % 3), L((i + 2) % 3), nu);
    os << "baudet_springs: brick " << b << " (sizes " << sizes_text(L) << ", nu = " << nu
       << ") has a non-positive eq. (10) edge stiffness along " << kAxis[i]
       << " (k = " << st.k_edge(i) << " N/m): ";
    if (a_max > 0)
      os << "the size along " << kAxis[i] << " must be < " << a_max
         << " m for this cross-section, or nu > " << baudet_min_nu(L)
         << " for these sizes (model.md section 5: 1x1xa needs a < 1.38 / 1.54 / 1.65 "
            "at nu = 0.1 / 0.3 / 0.45)";
    else
      os << "no size along " << kAxis[i] << " gives a positive stiffness at this nu; eq. (10) "
         << "needs nu > " << baudet_min_nu(L) << " for these sizes (-0.25 for a cube; "
         << "docs/models.md)";
    if (policy == NegativeStiffness::reject) throw InputError(os.str());
    if (policy == NegativeStiffness::warn) std::cerr << "warning: " << os.str() << "\n";
  }
  std::array<BrickSpring, 16> out;
  for (int e = 0; e < 12; ++e) {
    const int axis = e / 4;
    out[static_cast<size_t>(e)] = {kEdges[e][0], kEdges[e][1], st.k_edge(axis), L(axis)};
  }
  for (int d = 0; d < 4; ++d)
    out[static_cast<size_t>(12 + d)] = {kDiagonals[d][0], kDiagonals[d][1], st.k_diag, L.norm()};
  return out;
}

SpringSet baudet_springs(const mesh::HexMesh& mesh, double E, double nu, NegativeStiffness policy) {
  mesh::validate_elastic({E, nu}, "baudet_springs");
  validate_bricks(mesh);
  SpringAccumulator acc;
  for (int b = 0; b < mesh.num_bricks(); ++b)
    for (const BrickSpring& s : baudet_brick_springs(mesh, b, E, nu, policy))
      acc.add(mesh.bricks(b, s.a), mesh.bricks(b, s.b), s.k, s.rest_length);
  return acc.finish();
}

SpringSet baudet_springs_2d(const RectMesh& mesh, double E, double nu, NegativeStiffness policy) {
  mesh::validate_elastic({E, nu}, "baudet_springs_2d");
  SpringAccumulator acc;
  for (int c = 0; c < mesh.num_cells(); ++c) {
    const double l0 = mesh.sizes(c, 0), h0 = mesh.sizes(c, 1);
    const Eigen::Vector2d x0 = mesh.nodes.row(mesh.cells(c, 0)).transpose();
    for (int a = 0; a < 4; ++a) {
      const Eigen::Vector2d s((a & 1) ? l0 : 0, (a & 2) ? h0 : 0);
      const Eigen::Vector2d d = mesh.nodes.row(mesh.cells(c, a)).transpose() - x0;
      if (!(l0 > 0) || !(h0 > 0) || (d - s).cwiseAbs().maxCoeff() > 1e-9 * std::max(l0, h0)) {
        throw InputError("baudet_springs_2d: rectangle " + std::to_string(c) +
                         " is degenerate or inverted (sizes " + std::to_string(l0) + " x " +
                         std::to_string(h0) + " m, corner " + std::to_string(a) + ")");
      }
    }
    const double den = 4 * l0 * h0 * (1 + nu);
    const double kd = E * (l0 * l0 + h0 * h0) / den;                 // eq. (3), diagonals
    const double kx = E * (h0 * h0 * (3 * nu + 2) - l0 * l0) / den;  // eq. (3), edges of length l0
    const double ky = E * (l0 * l0 * (3 * nu + 2) - h0 * h0) / den;  // eq. (3), edges of length h0
    if (!(kx > 0) || !(ky > 0)) {
      std::ostringstream os;
      os << "baudet_springs_2d: rectangle " << c << " (sizes " << l0 << " x " << h0
         << " m, nu = " << nu << ") has a non-positive eq. (3) edge stiffness (k_x = " << kx
         << ", k_y = " << ky << " N/m); needs i^2 < (3 nu + 2) j^2 for both sizes";
      if (policy == NegativeStiffness::reject) throw InputError(os.str());
      if (policy == NegativeStiffness::warn) std::cerr << "warning: " << os.str() << "\n";
    }
    const auto& n = mesh.cells;
    acc.add(n(c, 0), n(c, 1), kx, l0);
    acc.add(n(c, 2), n(c, 3), kx, l0);
    acc.add(n(c, 0), n(c, 2), ky, h0);
    acc.add(n(c, 1), n(c, 3), ky, h0);
    acc.add(n(c, 0), n(c, 3), kd, std::hypot(l0, h0));
    acc.add(n(c, 1), n(c, 2), kd, std::hypot(l0, h0));
  }
  return acc.finish();
}

std::vector<std::array<int, 4>> brick_tetrahedra(int tets_per_brick, int parity) {
  if (tets_per_brick == 6) {
    // Kuhn split along the diagonal 0-7: one tetrahedron per axis order (a, b, c).
    std::vector<std::array<int, 4>> t;
    const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& p : perms) {
      const int a = 1 << p[0], b = a | (1 << p[1]);
      t.push_back({0, a, b, 7});
    }
    return t;
  }
  if (tets_per_brick == 5) {
    if (parity % 2 == 0)
      return {{1, 2, 4, 7}, {0, 1, 2, 4}, {3, 1, 2, 7}, {5, 1, 4, 7}, {6, 2, 4, 7}};
    return {{0, 3, 5, 6}, {1, 0, 3, 5}, {2, 0, 3, 6}, {4, 0, 5, 6}, {7, 3, 5, 6}};
  }
  throw InputError("vangelder_springs_3d: tets_per_brick = " + std::to_string(tets_per_brick) +
                   "; must be 5 or 6");
}

SpringSet vangelder_springs_3d(const mesh::HexMesh& mesh, double E, double nu, int tets_per_brick) {
  mesh::validate_elastic({E, nu}, "vangelder_springs_3d");
  mesh::validate(mesh);  // general trilinear bricks: the tetrahedra's volumes come from the nodes
  (void)brick_tetrahedra(tets_per_brick, 0);  // validates tets_per_brick
  SpringAccumulator acc;
  for (int b = 0; b < mesh.num_bricks(); ++b)
    for (const BrickSpring& s : vangelder_brick_springs(mesh, b, E, tets_per_brick))
      acc.add(mesh.bricks(b, s.a), mesh.bricks(b, s.b), s.k, s.rest_length);
  return acc.finish();
}

std::vector<BrickSpring> vangelder_brick_springs(const mesh::HexMesh& mesh, int b, double E,
                                                 int tets_per_brick) {
  int parity = 0;
  if (mesh.ijk.rows() == mesh.num_bricks()) parity = (mesh.ijk.row(b).sum() % 2 + 2) % 2;
  std::vector<BrickSpring> out;
  out.reserve(6 * static_cast<size_t>(tets_per_brick));
  for (const auto& t : brick_tetrahedra(tets_per_brick, parity)) {
    Eigen::Matrix3d M;
    std::array<Eigen::Vector3d, 4> x;
    for (int v = 0; v < 4; ++v) x[v] = mesh.nodes.row(mesh.bricks(b, t[v])).transpose();
    for (int v = 0; v < 3; ++v) M.col(v) = x[v + 1] - x[0];
    const double vol = std::abs(M.determinant()) / 6;
    for (int u = 0; u < 4; ++u)
      for (int v = u + 1; v < 4; ++v) {
        const double c2 = (x[v] - x[u]).squaredNorm();
        out.push_back({t[u], t[v], E * vol / c2, std::sqrt(c2)});
      }
  }
  return out;
}

SpringSet vangelder_springs_2d(const Eigen::MatrixX2d& nodes, const Eigen::MatrixX3i& triangles,
                               double E, double nu) {
  // Eq. (1) stays finite for |nu| < 1; nu = 0.5 is a Table 1 point of the spring network (the
  // continuum limit of section 1 does not apply to it), so (-1, 0.5] is accepted here: the one
  // model whose range is not mesh::validate_elastic's (which refuses nu = 0.5).
  if (!std::isfinite(E) || !(E > 0))
    throw InputError("vangelder_springs_2d: Young's modulus E = " + std::to_string(E) +
                     " Pa; must be > 0");
  if (!std::isfinite(nu) || !(nu > -1.0) || !(nu <= 0.5))
    throw InputError("vangelder_springs_2d: Poisson's ratio nu = " + std::to_string(nu) +
                     "; must satisfy -1 < nu <= 0.5");
  SpringAccumulator acc;
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    std::array<Eigen::Vector2d, 3> x;
    for (int v = 0; v < 3; ++v) {
      const int n = triangles(t, v);
      if (n < 0 || n >= nodes.rows()) {
        throw InputError("vangelder_springs_2d: triangle " + std::to_string(t) +
                         " refers to node " + std::to_string(n) + " outside the node list");
      }
      x[v] = nodes.row(n).transpose();
    }
    const Eigen::Vector2d e1 = x[1] - x[0], e2 = x[2] - x[0];
    const double area = 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
    if (!(area > 1e-14 * (e1.squaredNorm() + e2.squaredNorm()))) {
      throw InputError("vangelder_springs_2d: triangle " + std::to_string(t) +
                       " is degenerate (area " + std::to_string(area) + " m^2)");
    }
    for (int v = 0; v < 3; ++v) {
      const int p = (v + 1) % 3, q = (v + 2) % 3;  // edge c = (p, q), opposite vertex v
      const double c2 = (x[q] - x[p]).squaredNorm();
      const double a2 = (x[v] - x[p]).squaredNorm(), b2 = (x[v] - x[q]).squaredNorm();
      // eq. (1) (model.md section 2)
      const double k =
          E / (1 + nu) * area / c2 + E * nu / (1 - nu * nu) * (a2 + b2 - c2) / (8 * area);
      acc.add(triangles(t, p), triangles(t, q), k, std::sqrt(c2));
    }
  }
  return acc.finish();
}

}  // namespace mssfem::mss
