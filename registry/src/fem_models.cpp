// Registry entries of the deal.II finite elements on the study's own bricks (fem_reference/):
// the same mesh, sets and loads as every other model, displacements read at the brick corners.
#include <cmath>

#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/models/registry.hpp"

namespace mssfem::models {
namespace {

ModelEntry deal_ii_fe_q(int degree, std::string name, std::string description) {
  ModelEntry e;
  e.name = std::move(name);
  e.description = std::move(description);
  e.geometrically_nonlinear = false;
  e.passes_patch_test = true;
  e.solve = [degree](const mesh::Problem& p, const ModelSettings&, int) {
    fem_reference::FemOptions fo;
    fo.degree = degree;
    const fem_reference::FemSolution s = fem_reference::solve_fem(p, fo, p.mesh.nodes);
    StaticRun r;
    r.u = s.u_at_points;
    r.info = {{"solver", s.solver}, {"dofs", s.dofs}, {"iterations", s.iterations}};
    return r;
  };
  // Consistent mass: deal.II's ARPACK modal analysis of the same Q_p; lumped (Q1 only, the
  // fair comparison for the point masses of a mass-spring system): the identical Q1 stiffness
  // of models::LinearBrickModel with the bricks' lumped masses.
  e.masses = {MassKind::consistent};
  if (degree == 1) e.masses.push_back(MassKind::lumped);
  e.modal = [degree](const mesh::Problem& p, const ModelSettings&, MassKind mass, int modes) {
    if (mass == MassKind::lumped) {
      const auto q1 = make_brick_fem_model(p.mesh, p.material, BrickFormulation::q1);
      return modal_of_force_model(*q1, p, MassKind::lumped, modes);
    }
    fem_reference::FemOptions fo;
    fo.degree = degree;
    const fem_reference::FemModes m = fem_reference::solve_fem_modes(p, fo, modes, p.mesh.nodes);
    ModalRun r;
    r.frequency_hz = m.frequency_hz;
    r.shapes.resize(3 * p.mesh.num_nodes(), modes);
    for (int j = 0; j < modes; ++j)
      for (int n = 0; n < p.mesh.num_nodes(); ++n)
        r.shapes.block<3, 1>(3 * n, j) =
            m.shapes_at_points[static_cast<size_t>(j)].row(n).transpose();
    r.info = {{"solver", m.solver},
              {"dofs", m.dofs},
              {"arpack_iterations", m.iterations},
              {"mass", "consistent"}};
    return r;
  };
  // Lumped (Q1): the Eigen Q1 model through the mass-spring integrators; consistent: deal.II's
  // Newmark on the same Q_p (the only integrator with a consistent mass matrix here).
  e.transient = [degree](const mesh::Problem& p, const ModelSettings&, const TransientRequest& q) {
    if (q.mass == MassKind::lumped) {
      const auto q1 = make_brick_fem_model(p.mesh, p.material, BrickFormulation::q1);
      return transient_of_force_model(*q1, p, q);
    }
    if (q.integrator != mss::Integrator::newmark || !(q.dt > 0))
      throw InputError("transient: the consistent-mass run integrates with Newmark and a dt > 0");
    fem_reference::FemOptions fo;
    fo.degree = degree;
    fem_reference::TransientOptions to;
    to.dt = q.dt;
    to.steps = checked_count(q.duration / q.dt, "transient: steps = duration / dt");
    Eigen::MatrixX3d pts(static_cast<Eigen::Index>(q.nodes.size()), 3);
    for (size_t i = 0; i < q.nodes.size(); ++i)
      pts.row(static_cast<Eigen::Index>(i)) = p.mesh.nodes.row(q.nodes[i]);
    const fem_reference::FemTransient h = fem_reference::solve_fem_transient(p, fo, to, pts);
    TransientRun r;
    r.time = h.time;
    r.u = h.u_at_points;
    r.energy = h.energy;
    r.strain = h.strain_energy;
    r.dt = q.dt;
    r.info = {{"integrator", "newmark"}, {"dt", q.dt},     {"steps", to.steps},
              {"mass", "consistent"},    {"dofs", h.dofs}, {"solver", "deal.II newmark/cholmod"}};
    return r;
  };
  return e;
}

}  // namespace

ModelEntry fem_q1() {
  return deal_ii_fe_q(1, "fem-q1",
                      "trilinear FEM (deal.II FE_Q(1), 2x2x2 Gauss) on the same bricks");
}

ModelEntry fem_q2() {
  return deal_ii_fe_q(2, "fem-q2",
                      "27-node triquadratic FEM (deal.II FE_Q(2)) on the same bricks, read at "
                      "their corners");
}

}  // namespace mssfem::models
