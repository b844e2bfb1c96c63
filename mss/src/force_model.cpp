// Forces, energy and tangent of the mass-spring models; deterministic OpenMP loops: per-spring
// and per-element buffers are gathered per node in a fixed order (no atomics on doubles).
#include "mssfem/mss/force_model.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mss {

// Loops shorter than this run serially: forking threads costs more than the work (and spinning
// OpenMP threads on a loaded machine cost far more).
constexpr int kMinParallel = 4096;

Eigen::VectorXd flatten(const Eigen::MatrixX3d& m) {
  Eigen::VectorXd v(3 * m.rows());
  for (Eigen::Index i = 0; i < m.rows(); ++i) v.segment<3>(3 * i) = m.row(i).transpose();
  return v;
}

Eigen::MatrixX3d unflatten(const Eigen::VectorXd& v) {
  Eigen::MatrixX3d m(v.size() / 3, 3);
  for (Eigen::Index i = 0; i < m.rows(); ++i) m.row(i) = v.segment<3>(3 * i).transpose();
  return m;
}

MassSpringModel::MassSpringModel(Eigen::MatrixX3d rest_nodes, SpringSet springs,
                                 Eigen::VectorXd masses, std::optional<CorrectiveSet> corrective,
                                 bool planar)
    : rest_(flatten(rest_nodes)),
      masses_(std::move(masses)),
      springs_(std::move(springs)),
      corrective_(std::move(corrective)),
      planar_(planar) {
  const int n = static_cast<int>(rest_nodes.rows());
  if (masses_.size() != n) throw InputError("MassSpringModel: masses size != number of nodes");
  if (corrective_ && corrective_->rule == CorrectiveRule::none) corrective_.reset();
  // node -> springs
  sp_ptr_.assign(static_cast<size_t>(n) + 1, 0);
  for (int s = 0; s < springs_.num_springs(); ++s)
    for (int e = 0; e < 2; ++e) {
      const int p = springs_.nodes(s, e);
      if (p < 0 || p >= n) throw InputError("MassSpringModel: spring node out of range");
      ++sp_ptr_[static_cast<size_t>(p) + 1];
    }
  for (int i = 0; i < n; ++i) sp_ptr_[i + 1] += sp_ptr_[i];
  sp_idx_.resize(static_cast<size_t>(sp_ptr_.back()));
  {
    std::vector<int> fill(sp_ptr_.begin(), sp_ptr_.end() - 1);
    for (int s = 0; s < springs_.num_springs(); ++s)
      for (int e = 0; e < 2; ++e) sp_idx_[fill[springs_.nodes(s, e)]++] = 2 * s + e;
  }
  // node -> corrective corners
  co_ptr_.assign(static_cast<size_t>(n) + 1, 0);
  if (corrective_) {
    const int nc = corrective_->num_corners();
    for (int el = 0; el < corrective_->num_elements(); ++el)
      for (int a = 0; a < nc; ++a) ++co_ptr_[corrective_->corners(el, a) + 1];
    for (int i = 0; i < n; ++i) co_ptr_[i + 1] += co_ptr_[i];
    co_idx_.resize(static_cast<size_t>(co_ptr_.back()));
    std::vector<int> fill(co_ptr_.begin(), co_ptr_.end() - 1);
    for (int el = 0; el < corrective_->num_elements(); ++el)
      for (int a = 0; a < nc; ++a) co_idx_[fill[corrective_->corners(el, a)]++] = 8 * el + a;
  }
}

void MassSpringModel::check(const Eigen::VectorXd& x) const {
  if (x.size() != rest_.size()) {
    throw InputError("MassSpringModel: position vector has " + std::to_string(x.size()) +
                     " entries, expected " + std::to_string(rest_.size()));
  }
}

bool MassSpringModel::symmetric_tangent() const {
  return !corrective_ || corrective_->rule == CorrectiveRule::trace;
}

double MassSpringModel::energy(const Eigen::VectorXd& x) const {
  check(x);
  const int S = springs_.num_springs();
  double W = 0;
  // A fixed-schedule reduction over a fixed thread count is not bitwise reproducible across
  // thread counts; the sum is done sequentially over per-spring terms computed in parallel.
  Eigen::VectorXd w(S);
#pragma omp parallel for schedule(static) if (S > kMinParallel)
  for (int s = 0; s < S; ++s) {
    const double l =
        (x.segment<3>(3 * springs_.nodes(s, 1)) - x.segment<3>(3 * springs_.nodes(s, 0))).norm();
    const double dl = l - springs_.rest_length(s);
    w(s) = 0.5 * springs_.k(s) * dl * dl;  // model.md section 1
  }
  for (int s = 0; s < S; ++s) W += w(s);
  return W;
}

Eigen::VectorXd MassSpringModel::spring_forces(const Eigen::VectorXd& x) const {
  check(x);
  const int S = springs_.num_springs(), n = num_nodes();
  Eigen::Matrix<double, 3, Eigen::Dynamic> fq(3, S);  // force on node q of spring s
#pragma omp parallel for schedule(static) if (S > kMinParallel)
  for (int s = 0; s < S; ++s) {
    const Eigen::Vector3d d =
        x.segment<3>(3 * springs_.nodes(s, 1)) - x.segment<3>(3 * springs_.nodes(s, 0));
    const double l = d.norm();
    // f_q = -k (l - L0) d / l, f_p = -f_q (model.md section 1)
    fq.col(s) = l > 0 ? Eigen::Vector3d(-springs_.k(s) * (l - springs_.rest_length(s)) / l * d)
                      : Eigen::Vector3d::Zero();
  }
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * n);
#pragma omp parallel for schedule(static) if (n > kMinParallel)
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (int t = sp_ptr_[i]; t < sp_ptr_[i + 1]; ++t) {
      const int code = sp_idx_[t];
      acc += (code & 1) ? fq.col(code >> 1) : Eigen::Vector3d(-fq.col(code >> 1));
    }
    f.segment<3>(3 * i) = acc;
  }
  return f;
}

Eigen::VectorXd MassSpringModel::corrective_forces(const Eigen::VectorXd& x) const {
  check(x);
  const int n = num_nodes();
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * n);
  if (!corrective_) return f;
  const CorrectiveSet& cs = *corrective_;
  const int ne = cs.num_elements();
  std::vector<Eigen::Matrix<double, 3, 8>> buf(static_cast<size_t>(ne));
#pragma omp parallel for schedule(static) if (ne > kMinParallel / 8)
  for (int e = 0; e < ne; ++e)
    buf[static_cast<size_t>(e)] = element_corrective_forces(cs, e, x, load_scale_);
#pragma omp parallel for schedule(static) if (n > kMinParallel)
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (int t = co_ptr_[i]; t < co_ptr_[i + 1]; ++t)
      acc += buf[static_cast<size_t>(co_idx_[t] / 8)].col(co_idx_[t] % 8);
    f.segment<3>(3 * i) = acc;
  }
  return f;
}

Eigen::VectorXd MassSpringModel::forces(const Eigen::VectorXd& x) const {
  Eigen::VectorXd f = spring_forces(x);
  if (corrective_) f += corrective_forces(x);
  return f;
}

Eigen::VectorXd MassSpringModel::energy_gradient(const Eigen::VectorXd& x) const {
  return -spring_forces(x);
}

MassSpringModel::~MassSpringModel() = default;

/// The block pattern of the tangent (3 x 3 blocks per coupled node pair, all diagonal blocks) and,
/// per spring / element node pair and column component, the value slot of its first row: rows
/// 3a..3a+2 of a block are consecutive in its column, so slot + r addresses row 3a + r.
struct MassSpringModel::Pattern {
  SparseMatrix K;
  std::vector<long long> spring_slot;  // S x (2 x 2 blocks) x 3 columns
  std::vector<long long> elem_slot;    // E x (nc x nc blocks) x 3 columns
};

const MassSpringModel::Pattern& MassSpringModel::pattern(bool with_corrective) const {
  std::lock_guard<std::mutex> lock(pattern_mutex_);
  auto& slot = pattern_[with_corrective ? 1 : 0];
  if (slot) return *slot;
  const int n = num_nodes(), S = springs_.num_springs();
  const bool corr = with_corrective && corrective_;
  std::vector<std::vector<int>> rows(static_cast<size_t>(n));  // column node -> row nodes
  for (int i = 0; i < n; ++i) rows[static_cast<size_t>(i)].push_back(i);
  for (int s = 0; s < S; ++s) {
    const int p = springs_.nodes(s, 0), q = springs_.nodes(s, 1);
    rows[static_cast<size_t>(p)].push_back(q);
    rows[static_cast<size_t>(q)].push_back(p);
  }
  const int ne = corr ? corrective_->num_elements() : 0, nc = corr ? corrective_->num_corners() : 0;
  for (int e = 0; e < ne; ++e)
    for (int a = 0; a < nc; ++a)
      for (int b = 0; b < nc; ++b)
        rows[static_cast<size_t>(corrective_->corners(e, b))].push_back(corrective_->corners(e, a));
  for (auto& r : rows) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  auto pat = std::make_unique<Pattern>();
  std::vector<long long> colstart(static_cast<size_t>(3 * n) + 1, 0);
  for (int b = 0; b < n; ++b)
    for (int c = 0; c < 3; ++c)
      colstart[static_cast<size_t>(3 * b + c) + 1] =
          colstart[static_cast<size_t>(3 * b + c)] +
          3 * static_cast<long long>(rows[static_cast<size_t>(b)].size());
  const long long nnz = colstart.back();
  SparseMatrix& K = pat->K;
  K.resize(3 * n, 3 * n);
  K.makeCompressed();
  K.resizeNonZeros(nnz);
  for (int j = 0; j <= 3 * n; ++j)
    K.outerIndexPtr()[j] = static_cast<int>(colstart[static_cast<size_t>(j)]);
  for (int b = 0; b < n; ++b)
    for (int c = 0; c < 3; ++c) {
      long long k = colstart[static_cast<size_t>(3 * b + c)];
      for (int a : rows[static_cast<size_t>(b)])
        for (int r = 0; r < 3; ++r) {
          K.innerIndexPtr()[k] = 3 * a + r;
          K.valuePtr()[k++] = 0.0;
        }
    }
  const auto block_slot = [&](int a, int b, int c) {
    const auto& r = rows[static_cast<size_t>(b)];
    const long long pos = std::lower_bound(r.begin(), r.end(), a) - r.begin();
    return colstart[static_cast<size_t>(3 * b + c)] + 3 * pos;
  };
  pat->spring_slot.resize(static_cast<size_t>(S) * 12);
  for (int s = 0; s < S; ++s) {
    const int nd[2] = {springs_.nodes(s, 0), springs_.nodes(s, 1)};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        for (int c = 0; c < 3; ++c)
          pat->spring_slot[static_cast<size_t>(s) * 12 + static_cast<size_t>((2 * a + b) * 3 + c)] =
              block_slot(nd[a], nd[b], c);
  }
  pat->elem_slot.resize(static_cast<size_t>(ne) * static_cast<size_t>(nc * nc * 3));
  for (int e = 0; e < ne; ++e)
    for (int a = 0; a < nc; ++a)
      for (int b = 0; b < nc; ++b)
        for (int c = 0; c < 3; ++c)
          pat->elem_slot[(static_cast<size_t>(e) * static_cast<size_t>(nc * nc) +
                          static_cast<size_t>(a * nc + b)) *
                             3 +
                         static_cast<size_t>(c)] =
              block_slot(corrective_->corners(e, a), corrective_->corners(e, b), c);
  slot = std::move(pat);
  return *slot;
}

SparseMatrix MassSpringModel::assemble(const Eigen::VectorXd& x, bool with_corrective) const {
  check(x);
  const int S = springs_.num_springs();
  const Pattern& pat = pattern(with_corrective);
  SparseMatrix K = pat.K;  // zero values, final pattern
  double* val = K.valuePtr();
  // Blocks are computed in parallel per chunk and scattered sequentially in a fixed order:
  // deterministic sums, bounded buffers.
  constexpr int kChunk = 8192;
  std::vector<Eigen::Matrix3d> blocks(static_cast<size_t>(std::min(S, kChunk)));
  for (int s0 = 0; s0 < S; s0 += kChunk) {
    const int s1 = std::min(S, s0 + kChunk);
#pragma omp parallel for schedule(static) if (s1 - s0 > kMinParallel)
    for (int s = s0; s < s1; ++s) {
      const Eigen::Vector3d d =
          x.segment<3>(3 * springs_.nodes(s, 1)) - x.segment<3>(3 * springs_.nodes(s, 0));
      const double l = d.norm();
      Eigen::Matrix3d Ks = Eigen::Matrix3d::Zero();
      if (l > 0) {
        const Eigen::Vector3d e = d / l;
        const Eigen::Matrix3d P = e * e.transpose();
        // d2/dx2 of 1/2 k (l - L0)^2: k [e e^T + (1 - L0/l)(I - e e^T)]
        Ks = springs_.k(s) *
             (P + (1 - springs_.rest_length(s) / l) * (Eigen::Matrix3d::Identity() - P));
      }
      blocks[static_cast<size_t>(s - s0)] = Ks;
    }
    for (int s = s0; s < s1; ++s) {
      const Eigen::Matrix3d& Ks = blocks[static_cast<size_t>(s - s0)];
      const long long* sl = &pat.spring_slot[static_cast<size_t>(s) * 12];
      for (int ab = 0; ab < 4; ++ab) {
        const double sg = (ab == 0 || ab == 3) ? 1.0 : -1.0;  // K_pp = K_qq = Ks, K_pq = -Ks
        for (int c = 0; c < 3; ++c)
          for (int r = 0; r < 3; ++r) val[sl[ab * 3 + c] + r] += sg * Ks(r, c);
      }
    }
  }
  if (with_corrective && corrective_) {
    const CorrectiveSet& cs = *corrective_;
    const int ne = cs.num_elements(), nc = cs.num_corners();
    constexpr int kElemChunk = 1024;
    std::vector<Eigen::Matrix<double, 24, 24>> jac(static_cast<size_t>(std::min(ne, kElemChunk)));
    for (int e0 = 0; e0 < ne; e0 += kElemChunk) {
      const int e1 = std::min(ne, e0 + kElemChunk);
#pragma omp parallel for schedule(static) if (e1 - e0 > kMinParallel / 8)
      for (int e = e0; e < e1; ++e)
        jac[static_cast<size_t>(e - e0)] = element_corrective_jacobian(cs, e, x, load_scale_);
      for (int e = e0; e < e1; ++e) {
        const auto& J = jac[static_cast<size_t>(e - e0)];
        const long long* sl =
            &pat.elem_slot[static_cast<size_t>(e) * static_cast<size_t>(nc * nc * 3)];
        for (int a = 0; a < nc; ++a)
          for (int b = 0; b < nc; ++b)
            for (int c = 0; c < 3; ++c)
              for (int r = 0; r < 3; ++r)
                val[sl[(a * nc + b) * 3 + c] + r] -= J(3 * a + r, 3 * b + c);  // K = -df/dx
      }
    }
  }
  return K;
}

SparseMatrix MassSpringModel::tangent(const Eigen::VectorXd& x) const {
  return assemble(x, true);
}
SparseMatrix MassSpringModel::energy_hessian(const Eigen::VectorXd& x) const {
  return assemble(x, false);
}

ModelKind parse_model_kind(const std::string& name) {
  if (name == "baudet") return ModelKind::baudet;
  if (name == "vangelder") return ModelKind::vangelder;
  throw InputError("model '" + name + "' is unknown; expected baudet or vangelder");
}

namespace {
void check_rho(double rho) {
  if (!std::isfinite(rho) || rho < 0) {
    throw InputError("material: density rho = " + std::to_string(rho) + " kg/m^3; must be >= 0");
  }
}
}  // namespace

Eigen::VectorXd lumped_masses(const mesh::HexMesh& mesh, double rho) {
  check_rho(rho);
  Eigen::VectorXd m = Eigen::VectorXd::Zero(mesh.num_nodes());
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    const double mb = rho * mesh.sizes.row(b).prod() / 8;  // rho V0 / 8 per corner
    for (int a = 0; a < 8; ++a) m(mesh.bricks(b, a)) += mb;
  }
  return m;
}

std::unique_ptr<MassSpringModel> make_model(const mesh::HexMesh& mesh,
                                            const mesh::Material& material,
                                            const ModelOptions& opt) {
  validate_elastic(material.E, material.nu, "material");
  check_rho(material.rho);
  validate_bricks(mesh);
  Eigen::VectorXd m = lumped_masses(mesh, material.rho);
  if (opt.kind == ModelKind::vangelder) {
    return std::make_unique<MassSpringModel>(
        mesh.nodes, vangelder_springs_3d(mesh, material.E, material.nu, opt.tets_per_brick),
        std::move(m));
  }
  std::optional<CorrectiveSet> cs;
  if (opt.rule != CorrectiveRule::none)
    cs = baudet_corrective(mesh, material.E, material.nu, opt.rule);
  return std::make_unique<MassSpringModel>(
      mesh.nodes, baudet_springs(mesh, material.E, material.nu, opt.negative_stiffness),
      std::move(m), std::move(cs));
}

std::unique_ptr<MassSpringModel> make_baudet_model_2d(const RectMesh& mesh,
                                                      const mesh::Material& material,
                                                      CorrectiveRule rule) {
  validate_elastic(material.E, material.nu, "material");
  check_rho(material.rho);
  Eigen::VectorXd m = Eigen::VectorXd::Zero(mesh.num_nodes());
  for (int c = 0; c < mesh.num_cells(); ++c)
    for (int a = 0; a < 4; ++a) m(mesh.cells(c, a)) += material.rho * mesh.sizes.row(c).prod() / 4;
  std::optional<CorrectiveSet> cs;
  if (rule != CorrectiveRule::none) cs = baudet_corrective_2d(mesh, material.E, material.nu, rule);
  return std::make_unique<MassSpringModel>(embed_2d(mesh.nodes),
                                           baudet_springs_2d(mesh, material.E, material.nu),
                                           std::move(m), std::move(cs), true);
}

std::unique_ptr<MassSpringModel> make_vangelder_model_2d(const Eigen::MatrixX2d& nodes,
                                                         const Eigen::MatrixX3i& triangles,
                                                         const mesh::Material& material) {
  SpringSet s = vangelder_springs_2d(nodes, triangles, material.E, material.nu);
  check_rho(material.rho);
  Eigen::VectorXd m = Eigen::VectorXd::Zero(nodes.rows());
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    const Eigen::Vector2d e1 = nodes.row(triangles(t, 1)) - nodes.row(triangles(t, 0));
    const Eigen::Vector2d e2 = nodes.row(triangles(t, 2)) - nodes.row(triangles(t, 0));
    const double area = 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
    for (int v = 0; v < 3; ++v) m(triangles(t, v)) += material.rho * area / 3;
  }
  return std::make_unique<MassSpringModel>(embed_2d(nodes), std::move(s), std::move(m),
                                           std::nullopt, true);
}

}  // namespace mssfem::mss
