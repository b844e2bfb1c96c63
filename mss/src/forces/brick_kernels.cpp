// Per-brick kernels of the mass-spring models (model.md sections 1 and 4).
#include "mssfem/mss/forces/brick_kernels.hpp"

#include <string>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mss {

BrickModel make_brick_model(const mesh::HexMesh& mesh, const mesh::Material& material,
                            const ModelOptions& opt) {
  mesh::validate(material);
  BrickModel m;
  m.corners = mesh.bricks;
  m.offset.assign(1, 0);
  if (opt.kind == ModelKind::vangelder) {
    // Tetrahedra of general trilinear bricks; the bricks may be a subset over all the nodes.
    if (mesh.num_bricks() > 0) mesh::validate(mesh, /*every_node_used=*/false);
    (void)brick_tetrahedra(opt.tets_per_brick, 0);  // validates tets_per_brick
    for (int b = 0; b < mesh.num_bricks(); ++b) {
      for (const BrickSpring& s : vangelder_brick_springs(mesh, b, material.E, opt.tets_per_brick))
        m.springs.push_back(s);
      m.offset.push_back(static_cast<int>(m.springs.size()));
    }
    return m;
  }
  validate_bricks(mesh);
  m.springs.reserve(16 * static_cast<size_t>(mesh.num_bricks()));
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    for (const BrickSpring& s :
         baudet_brick_springs(mesh, b, material.E, material.nu, opt.negative_stiffness))
      m.springs.push_back(s);
    m.offset.push_back(static_cast<int>(m.springs.size()));
  }
  m.corrective = corrective_elements(mesh, material, opt);
  return m;
}

BrickModel make_brick_model(const mesh::Problem& problem, const mesh::HexMesh& bricks,
                            const ModelOptions& opt) {
  return make_brick_model(bricks, problem.material, with_problem_loads(problem, bricks, opt));
}

ElementPositions brick_positions(const BrickModel& m, int b, const Eigen::VectorXd& x) {
  ElementPositions xe;
  for (int a = 0; a < 8; ++a) xe.col(a) = x.segment<3>(3 * m.corners(b, a));
  return xe;
}

double brick_energy(const BrickModel& m, int b, const ElementPositions& xe) {
  double W = 0;
  for (int s = m.offset[static_cast<size_t>(b)]; s < m.offset[static_cast<size_t>(b) + 1]; ++s) {
    const BrickSpring& sp = m.springs[static_cast<size_t>(s)];
    const double dl = (xe.col(sp.b) - xe.col(sp.a)).norm() - sp.rest_length;
    W += 0.5 * sp.k * dl * dl;  // model.md section 1
  }
  return W;
}

Eigen::Matrix<double, 3, 8> brick_forces(const BrickModel& m, int b, const ElementPositions& xe) {
  Eigen::Matrix<double, 3, 8> f = Eigen::Matrix<double, 3, 8>::Zero();
  for (int s = m.offset[static_cast<size_t>(b)]; s < m.offset[static_cast<size_t>(b) + 1]; ++s) {
    const BrickSpring& sp = m.springs[static_cast<size_t>(s)];
    const Eigen::Vector3d d = xe.col(sp.b) - xe.col(sp.a);
    const double l = d.norm();
    if (!(l > 0)) continue;
    const Eigen::Vector3d fq = -sp.k * (l - sp.rest_length) / l * d;  // model.md section 1
    f.col(sp.b) += fq;
    f.col(sp.a) -= fq;
  }
  if (m.corrective) f += element_corrective_forces(*m.corrective, b, xe, m.load_scale);
  return f;
}

Eigen::Matrix3d spring_hessian_block(const Eigen::Vector3d& d, double k, double rest_length) {
  const double l = d.norm();
  if (!(l > 0)) return Eigen::Matrix3d::Zero();
  const Eigen::Vector3d e = d / l;
  const Eigen::Matrix3d P = e * e.transpose();
  return k * (P + (1 - rest_length / l) * (Eigen::Matrix3d::Identity() - P));
}

BrickTangent brick_tangent(const BrickModel& m, int b, const ElementPositions& xe) {
  BrickTangent K = BrickTangent::Zero();
  for (int s = m.offset[static_cast<size_t>(b)]; s < m.offset[static_cast<size_t>(b) + 1]; ++s) {
    const BrickSpring& sp = m.springs[static_cast<size_t>(s)];
    const Eigen::Matrix3d Ks =
        spring_hessian_block(xe.col(sp.b) - xe.col(sp.a), sp.k, sp.rest_length);
    K.block<3, 3>(3 * sp.a, 3 * sp.a) += Ks;
    K.block<3, 3>(3 * sp.b, 3 * sp.b) += Ks;
    K.block<3, 3>(3 * sp.a, 3 * sp.b) -= Ks;
    K.block<3, 3>(3 * sp.b, 3 * sp.a) -= Ks;
  }
  if (m.corrective) K -= element_corrective_jacobian(*m.corrective, b, xe, m.load_scale);
  return K;
}

}  // namespace mssfem::mss
