// The start of every deal.II problem of fem_reference (problem_setup.hpp): validation of a
// mesh::Problem, its coarse triangulation, and the grid, DoFs, Dirichlet constraints, point
// values and .vtu output of one Q_p problem.
#include "problem_setup.hpp"

#include <deal.II/base/mpi.h>
#include <deal.II/dofs/dof_renumbering.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/vector_tools.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "postprocessing.hpp"
#include "shared_solve.hpp"

namespace mssfem::fem_reference::detail {

// ---------------------------------------------------------------------------------------------
// Input checks (the errors name the offending item).

namespace {
// The prescribed (node, component) pairs must fix all six rigid-body modes, else the stiffness
// is singular (a direct solver may return garbage with a small residual). Modes at scaled,
// centred positions; rank test on the 6x6 Gram matrix. Face sets constrain at least their
// corner nodes, and the extra face DOFs cannot add rank beyond the faces' affine hull.
void check_rigid_body_modes(const mesh::Problem& p) {
  const auto& mesh = p.mesh;
  const Eigen::Vector3d lo = mesh.nodes.colwise().minCoeff(), hi = mesh.nodes.colwise().maxCoeff();
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double scale = std::max((hi - lo).norm(), 1e-300);
  std::vector<std::array<bool, 3>> fixed(static_cast<size_t>(mesh.num_nodes()),
                                         {false, false, false});
  for (const auto& d : p.dirichlet)
    for (int n : p.sets.at(d.set).nodes)
      for (int c = 0; c < 3; ++c)
        fixed[static_cast<size_t>(n)][static_cast<size_t>(c)] |=
            d.components[static_cast<size_t>(c)];
  Eigen::Matrix<double, 6, 6> gram = Eigen::Matrix<double, 6, 6>::Zero();
  for (int n = 0; n < mesh.num_nodes(); ++n) {
    const Eigen::Vector3d X = (mesh.nodes.row(n).transpose() - centre) / scale;
    for (int c = 0; c < 3; ++c) {
      if (!fixed[static_cast<size_t>(n)][static_cast<size_t>(c)]) continue;
      Eigen::Matrix<double, 6, 1> r = Eigen::Matrix<double, 6, 1>::Zero();
      r[c] = 1;
      const Eigen::Vector3d rot[3] = {{0, -X.z(), X.y()}, {X.z(), 0, -X.x()}, {-X.y(), X.x(), 0}};
      for (int k = 0; k < 3; ++k) r[3 + k] = rot[k][c];
      gram += r * r.transpose();
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(gram);
  if (eig.eigenvalues()[0] <= 1e-10 * std::max(eig.eigenvalues()[5], 1.0)) {
    const Eigen::Matrix<double, 6, 1> v = eig.eigenvectors().col(0);
    static const char* names[6] = {"x-translation", "y-translation", "z-translation",
                                   "x-rotation",    "y-rotation",    "z-rotation"};
    Eigen::Index k = 0;
    v.cwiseAbs().maxCoeff(&k);
    throw InputError(where() + "the Dirichlet conditions leave a rigid-body mode free (mostly " +
                     names[k] + "): the stiffness is singular; constrain more components/nodes");
  }
}

}  // namespace

void check_input(const mesh::Problem& p, const FemOptions& o, const Eigen::MatrixX3d& points) {
  if (o.degree < 1 || o.degree > 3)
    throw InputError(where() + "degree " + std::to_string(o.degree) + " is not in {1, 2, 3}");
  if (o.refinements < 0 || o.refinements > 8)
    throw InputError(where() + "refinements " + std::to_string(o.refinements) +
                     " is not in [0, 8]");
  if (!(o.cg_rtol > 0 && o.cg_rtol < 1))
    throw InputError(where() + "cg_rtol must be in (0, 1), got " + std::to_string(o.cg_rtol));
  if (o.max_iterations < 1)
    throw InputError(where() + "max_iterations must be >= 1, got " +
                     std::to_string(o.max_iterations));
  mesh::validate(p.material, where() + "material");
  const auto& mesh = p.mesh;
  if (mesh.num_bricks() == 0) throw InputError(where() + "the mesh has no bricks");
  for (int b = 0; b < mesh.num_bricks(); ++b)
    for (int a = 0; a < 8; ++a)
      if (mesh.bricks(b, a) < 0 || mesh.bricks(b, a) >= mesh.num_nodes())
        throw InputError(where() + "brick " + std::to_string(b) + " has corner index " +
                         std::to_string(mesh.bricks(b, a)) + " outside [0, " +
                         std::to_string(mesh.num_nodes()) + ")");
  if (!mesh.nodes.allFinite()) throw InputError(where() + "mesh nodes are not finite");

  auto find = [&](const std::string& what, const std::string& name) -> const mesh::BoundarySet& {
    auto it = p.sets.find(name);
    if (it == p.sets.end())
      throw InputError(where() + what + " refers to unknown boundary set '" + name + "'");
    if (it->second.faces.empty() && it->second.nodes.empty())
      throw InputError(where() + what + " acts on boundary set '" + name +
                       "', which is empty (no faces, no nodes)");
    for (int n : it->second.nodes)
      if (n < 0 || n >= mesh.num_nodes())
        throw InputError(where() + "boundary set '" + name + "' has node " + std::to_string(n) +
                         " outside the mesh");
    for (const auto& f : it->second.faces)
      if (f.brick < 0 || f.brick >= mesh.num_bricks() || f.face < 0 || f.face > 5)
        throw InputError(where() + "boundary set '" + name + "' has an invalid face (brick " +
                         std::to_string(f.brick) + ", face " + std::to_string(f.face) + ")");
    return it->second;
  };
  if (p.dirichlet.empty())
    throw InputError(where() +
                     "no Dirichlet condition: the model is unconstrained (its 6 rigid-body modes "
                     "make the stiffness singular); prescribe displacements on a boundary set");
  for (const auto& d : p.dirichlet) {
    find("Dirichlet condition", d.set);
    if (!d.components[0] && !d.components[1] && !d.components[2])
      throw InputError(where() + "Dirichlet condition on set '" + d.set + "' selects no component");
    if (!d.value.allFinite())
      throw InputError(where() + "Dirichlet value on set '" + d.set + "' is not finite");
  }
  // A load's set must hold what the load acts on (faces for a traction, nodes for a point load).
  auto check_load = [&](const std::string& what, const std::string& value_name,
                        const std::string& set, bool on_faces, const Eigen::Vector3d& value) {
    const auto& s = find(what, set);
    if (on_faces ? s.faces.empty() : s.nodes.empty())
      throw InputError(where() + what + " acts on boundary set '" + set + "', which has no " +
                       (on_faces ? "faces" : "nodes"));
    if (!value.allFinite())
      throw InputError(where() + value_name + " on set '" + set + "' is not finite");
  };
  for (const auto& t : p.tractions)
    check_load("surface traction", "traction", t.set, true, t.traction);
  for (const auto& l : p.point_loads) check_load("point load", "point load", l.set, false, l.force);
  check_rigid_body_modes(p);
  if (p.gravity && !p.gravity->allFinite()) throw InputError(where() + "gravity is not finite");
  if (points.size() > 0 && !points.allFinite())
    throw InputError(where() + "sample points are not finite");
  mesh::validate(p);
}

// ---------------------------------------------------------------------------------------------
// Mesh conversion.

// Creates the coarse triangulation (one cell per brick, same vertices) with boundary ids of
// the used face sets.
BoundaryIds build_triangulation(const mesh::Problem& p,
                                parallel::distributed::Triangulation<dim>& tria) {
  const auto& mesh = p.mesh;
  std::vector<Point<dim>> vertices(static_cast<size_t>(mesh.num_nodes()));
  for (int n = 0; n < mesh.num_nodes(); ++n)
    vertices[static_cast<size_t>(n)] =
        Point<dim>(mesh.nodes(n, 0), mesh.nodes(n, 1), mesh.nodes(n, 2));
  std::vector<CellData<dim>> cells(static_cast<size_t>(mesh.num_bricks()));
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    auto& c = cells[static_cast<size_t>(b)];
    for (int a = 0; a < 8; ++a)  // a = sx + 2 sy + 4 sz is deal.II's lexicographic hex order
      c.vertices[static_cast<unsigned>(a)] = static_cast<unsigned>(mesh.bricks(b, a));
    c.material_id = 0;
  }
  try {
    tria.create_triangulation(vertices, cells, SubCellData());
  } catch (const std::exception& e) {
    throw InputError(where() + "deal.II rejected the brick mesh: " + e.what());
  }

  // Coarse cells by brick: matched through their vertex indices (robust to any reordering).
  std::map<std::array<unsigned, 8>, int> brick_of_key;
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    std::array<unsigned, 8> key;
    for (int a = 0; a < 8; ++a)
      key[static_cast<size_t>(a)] = static_cast<unsigned>(mesh.bricks(b, a));
    brick_of_key[key] = b;
  }
  std::vector<Triangulation<dim>::cell_iterator> cell_of_brick(
      static_cast<size_t>(mesh.num_bricks()), tria.end());
  for (auto cell = tria.begin(0); cell != tria.end(0); ++cell) {
    std::array<unsigned, 8> key;
    for (unsigned v = 0; v < 8; ++v) key[v] = cell->vertex_index(v);
    auto it = brick_of_key.find(key);
    if (it == brick_of_key.end())
      throw SolverError(where() + "internal: coarse cell " + std::to_string(cell->index()) +
                        " matches no brick");
    cell_of_brick[static_cast<size_t>(it->second)] = cell;
  }

  BoundaryIds ids;
  auto use = [&](const std::string& name) {
    if (ids.id_of_set.count(name)) return;
    const auto& s = p.sets.at(name);
    if (s.faces.empty()) return;  // node-only set: no boundary id
    const auto id = static_cast<types::boundary_id>(ids.id_of_set.size() + 1);
    ids.id_of_set[name] = id;
  };
  for (const auto& d : p.dirichlet) use(d.set);
  for (const auto& t : p.tractions) use(t.set);

  std::map<std::pair<int, int>, std::string> owner;  // (brick, face) -> set name
  for (const auto& [name, id] : ids.id_of_set) {
    for (const auto& f : p.sets.at(name).faces) {
      auto cell = cell_of_brick[static_cast<size_t>(f.brick)];
      const unsigned face_no = static_cast<unsigned>(f.face);  // 2 axis + side = deal.II's
      if (!cell->face(face_no)->at_boundary())
        throw InputError(where() + "boundary set '" + name + "' has face " +
                         std::to_string(f.face) + " of brick " + std::to_string(f.brick) +
                         ", which is not on the mesh boundary");
      auto [it, inserted] = owner.emplace(std::make_pair(f.brick, f.face), name);
      if (!inserted && it->second != name)
        throw InputError(where() + "face " + std::to_string(f.face) + " of brick " +
                         std::to_string(f.brick) + " belongs to both boundary sets '" + it->second +
                         "' and '" + name + "', which carry different conditions; split the sets");
      cell->face(face_no)->set_boundary_id(id);
    }
  }
  return ids;
}

// ---------------------------------------------------------------------------------------------
// One Q_p problem: grid, DoFs, constraints, point values, output.

namespace {
// Dirichlet values by DOF, conditions in order (a later condition on the same DOF overrides):
// the faces of face sets (interpolated) and the nodes of every set (coarse vertices keep their
// index through refinement).
std::map<types::global_dof_index, double> prescribed_values(const mesh::Problem& p,
                                                            const BoundaryIds& ids,
                                                            const Mapping<dim>& mapping,
                                                            const DoFHandler<dim>& dof_handler) {
  const FiniteElement<dim>& fe = dof_handler.get_fe();
  const int n_nodes = p.mesh.num_nodes();
  std::map<types::global_dof_index, double> prescribed;
  for (const auto& d : p.dirichlet) {
    const auto& set = p.sets.at(d.set);
    std::vector<bool> mask_bits(dim);
    for (unsigned c = 0; c < dim; ++c) mask_bits[c] = d.components[c];
    const ComponentMask mask(mask_bits);
    if (auto it = ids.id_of_set.find(d.set); it != ids.id_of_set.end()) {
      std::map<types::global_dof_index, double> bv;
      Vector<double> value(dim);
      for (unsigned c = 0; c < dim; ++c) value[c] = d.value[c];
      if (d.field)
        VectorTools::interpolate_boundary_values(mapping, dof_handler, it->second,
                                                 FieldFunction(d.field), bv, mask);
      else
        VectorTools::interpolate_boundary_values(mapping, dof_handler, it->second,
                                                 Functions::ConstantFunction<dim>(value), bv, mask);
      for (const auto& [dof, v] : bv) prescribed[dof] = v;
    }
    std::vector<char> in_set(static_cast<size_t>(n_nodes), 0);
    for (int n : set.nodes) in_set[static_cast<size_t>(n)] = 1;
    for (const auto& cell : dof_handler.active_cell_iterators()) {
      if (cell->is_artificial()) continue;
      for (unsigned v = 0; v < GeometryInfo<dim>::vertices_per_cell; ++v) {
        const unsigned vi = cell->vertex_index(v);
        if (vi >= static_cast<unsigned>(n_nodes) || !in_set[vi]) continue;
        const Eigen::Vector3d value = d.field ? d.field(p.mesh.nodes.row(vi).transpose()) : d.value;
        for (unsigned k = 0; k < fe.n_dofs_per_vertex(); ++k) {
          const unsigned c = fe.system_to_component_index(v * fe.n_dofs_per_vertex() + k).first;
          if (d.components[c]) prescribed[cell->vertex_dof_index(v, k)] = value[c];
        }
      }
    }
  }
  return prescribed;
}

}  // namespace

ProblemSetup::ProblemSetup(const mesh::Problem& p_, const FemOptions& o_, const MPI_Comm comm_,
                           const bool support_point_wise)
    : p(p_),
      o(o_),
      comm(comm_),
      tria(comm),
      mapping(1),
      fe(FE_Q<dim>(static_cast<unsigned>(o.degree)), dim),
      dof_handler(tria) {
  make_grid();
  setup_dofs(support_point_wise);
}

// The bricks, refined and moved by the vertex transform.
void ProblemSetup::make_grid() {
  ids = build_triangulation(p, tria);
  if (o.refinements > 0) tria.refine_global(static_cast<unsigned>(o.refinements));
  if (o.vertex_transform)
    GridTools::transform(
        [&](const Point<dim>& x) {
          const Eigen::Vector3d y = o.vertex_transform(Eigen::Vector3d(x[0], x[1], x[2]));
          return Point<dim>(y[0], y[1], y[2]);
        },
        tria);
}

void ProblemSetup::setup_dofs(const bool support_point_wise) {
  dof_handler.distribute_dofs(fe);
  if (support_point_wise) DoFRenumbering::support_point_wise(dof_handler);
  owned = dof_handler.locally_owned_dofs();
  DoFTools::extract_locally_relevant_dofs(dof_handler, relevant);
  prescribed = prescribed_values(p, ids, mapping, dof_handler);
  const double n_prescribed = Utilities::MPI::sum(
      static_cast<double>(std::count_if(prescribed.begin(), prescribed.end(),
                                        [&](const auto& e) { return owned.is_element(e.first); })),
      comm);
  if (n_prescribed < 1)
    throw InputError(where() + "the Dirichlet conditions constrain no degree of freedom");
}

AffineConstraints<double> ProblemSetup::constraints(
    const std::function<double(Dof, double)>& value) const {
  AffineConstraints<double> c(relevant);
  DoFTools::make_hanging_node_constraints(dof_handler, c);
  for (const auto& [dof, g] : prescribed) {
    if (!relevant.is_element(dof)) continue;
    c.add_line(dof);
    if (value) c.set_inhomogeneity(dof, value(dof, g));
  }
  c.close();
  return c;
}

void ProblemSetup::sample(const Vec& u, const Eigen::MatrixX3d& pts, FemSolution& sol) const {
  sol.u_at_points =
      sample_displacements(p, static_cast<bool>(o.vertex_transform), dof_handler, mapping, u, pts);
  if (pts.rows() > 0) sol.max_abs_u = sol.u_at_points.rowwise().norm().maxCoeff();
}

void ProblemSetup::write_vtu(const Vec& u, const DataPostprocessor<dim>& field,
                             const bool subdomain, const std::string& vtu_path) const {
  DataOut<dim> out;
  out.attach_dof_handler(dof_handler);
  std::vector<DataComponentInterpretation::DataComponentInterpretation> interp(
      dim, DataComponentInterpretation::component_is_part_of_vector);
  out.add_data_vector(u, std::vector<std::string>(dim, "displacement"), DataOut<dim>::type_dof_data,
                      interp);
  out.add_data_vector(u, field);
  Vector<float> rank(subdomain ? tria.n_active_cells() : 0);
  if (subdomain) {
    rank = static_cast<float>(tria.locally_owned_subdomain());
    out.add_data_vector(rank, "subdomain");
  }
  out.build_patches(mapping, static_cast<unsigned>(o.degree));
  const std::string tmp = vtu_path + ".tmp";
  out.write_vtu_in_parallel(tmp, comm);
  MPI_Barrier(comm);
  if (Utilities::MPI::this_mpi_process(comm) == 0 &&
      std::rename(tmp.c_str(), vtu_path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(where() + "cannot write '" + vtu_path + "'");
  }
  MPI_Barrier(comm);
}

}  // namespace mssfem::fem_reference::detail
