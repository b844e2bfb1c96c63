#pragma once
// Internal to fem_reference: the load vector of a mesh::Problem's loads (gravity rho g, body
// force fields, surface tractions, point loads), shared by the static reference and the
// finite-strain one, for which they are dead loads: fixed in direction and magnitude in the
// reference configuration, so the same vector at every Newton iteration.
#include <deal.II/base/geometry_info.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector.h>

#include <map>
#include <vector>

#include "mssfem/fem_reference/fem_reference.hpp"
#include "problem_setup.hpp"

namespace mssfem::fem_reference::detail {

class DeadLoads {
 public:
  DeadLoads(const mesh::Problem& p, const FemOptions& o, const BoundaryIds& ids) : p_(p), o_(o) {
    if (p.gravity) body_ = p.material.rho * *p.gravity;
    for (const auto& t : p.tractions) {
      const auto id = ids.id_of_set.at(t.set);
      traction_of_id_.try_emplace(id, Eigen::Vector3d::Zero());
      if (t.field)
        traction_fields_of_id_[id].push_back(t.field);
      else
        traction_of_id_[id] += t.traction;
    }
  }

  /// cell_rhs += int N_i f dV + int_{loaded faces} N_i t dA on `cell`; fev is reinit'ed on the
  /// cell (values, JxW, quadrature points), fefv (same flags) is reinit'ed here per face.
  template <class CellIterator>
  void add_cell_loads(const CellIterator& cell, const dealii::FEValues<3>& fev,
                      dealii::FEFaceValues<3>& fefv, dealii::Vector<double>& cell_rhs) const {
    const auto& fe = fev.get_fe();
    const unsigned ndpc = fe.n_dofs_per_cell();
    for (unsigned q = 0; q < fev.n_quadrature_points; ++q) {
      Eigen::Vector3d f = body_;
      if (o_.extra_body_force || p_.body_force) {
        const auto& x = fev.quadrature_point(q);
        if (o_.extra_body_force) f += o_.extra_body_force(Eigen::Vector3d(x[0], x[1], x[2]));
        if (p_.body_force) f += p_.body_force(Eigen::Vector3d(x[0], x[1], x[2]));
      }
      if (f.isZero(0)) continue;
      for (unsigned i = 0; i < ndpc; ++i)
        cell_rhs(i) +=
            fev.shape_value(i, q) * f[fe.system_to_component_index(i).first] * fev.JxW(q);
    }
    for (unsigned fno = 0; fno < dealii::GeometryInfo<3>::faces_per_cell; ++fno) {
      if (!cell->face(fno)->at_boundary()) continue;
      auto it = traction_of_id_.find(cell->face(fno)->boundary_id());
      if (it == traction_of_id_.end()) continue;
      fefv.reinit(cell, fno);
      const auto fields = traction_fields_of_id_.find(it->first);
      for (unsigned q = 0; q < fefv.n_quadrature_points; ++q) {
        Eigen::Vector3d t = it->second;
        if (fields != traction_fields_of_id_.end()) {
          const auto& x = fefv.quadrature_point(q);
          for (const auto& field : fields->second) t += field(Eigen::Vector3d(x[0], x[1], x[2]));
        }
        for (unsigned i = 0; i < ndpc; ++i)
          cell_rhs(i) +=
              fefv.shape_value(i, q) * t[fe.system_to_component_index(i).first] * fefv.JxW(q);
      }
    }
  }

  /// rhs += the point loads on the owned, unconstrained vertex DOFs of their nodes (after the
  /// cells; assignment per DOF, so a DOF shared by several cells gets its node force once).
  void add_point_loads(const dealii::DoFHandler<3>& dof_handler,
                       const dealii::AffineConstraints<double>& constraints,
                       dealii::TrilinosWrappers::MPI::Vector& rhs) const {
    if (p_.point_loads.empty()) return;
    const auto& fe = dof_handler.get_fe();
    const auto& owned = dof_handler.locally_owned_dofs();
    const int n_nodes = p_.mesh.num_nodes();
    std::map<dealii::types::global_dof_index, double> point_force;
    std::vector<Eigen::Vector3d> node_force(static_cast<size_t>(n_nodes), Eigen::Vector3d::Zero());
    for (const auto& l : p_.point_loads)
      for (int n : p_.sets.at(l.set).nodes) node_force[static_cast<size_t>(n)] += l.force;
    for (const auto& cell : dof_handler.active_cell_iterators()) {
      if (!cell->is_locally_owned()) continue;
      for (unsigned v = 0; v < dealii::GeometryInfo<3>::vertices_per_cell; ++v) {
        const unsigned vi = cell->vertex_index(v);
        if (vi >= static_cast<unsigned>(n_nodes)) continue;
        for (unsigned k = 0; k < fe.n_dofs_per_vertex(); ++k) {
          const auto dof = cell->vertex_dof_index(v, k);
          const unsigned c = fe.system_to_component_index(v * fe.n_dofs_per_vertex() + k).first;
          if (owned.is_element(dof) && !constraints.is_constrained(dof))
            point_force[dof] = node_force[vi][c];
        }
      }
    }
    if (point_force.empty()) return;
    std::vector<dealii::types::global_dof_index> idx;
    std::vector<double> val;
    for (const auto& [dof, f] : point_force) {
      idx.push_back(dof);
      val.push_back(f);
    }
    rhs.add(idx, val);
  }

 private:
  const mesh::Problem& p_;
  const FemOptions& o_;
  Eigen::Vector3d body_ = Eigen::Vector3d::Zero();
  std::map<dealii::types::boundary_id, Eigen::Vector3d> traction_of_id_;
  std::map<dealii::types::boundary_id, std::vector<mesh::Field>> traction_fields_of_id_;
};

}  // namespace mssfem::fem_reference::detail
