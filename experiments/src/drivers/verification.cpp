// The verification study (verification.hpp): every registered model that accepts each mesh, on
// the patch tests, the manufactured solution, MacNeal-Harder and Cook's membrane.
#include "mssfem/experiments/drivers/verification.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPatchTolerance = 1e-10;  // relative: FEM reproduces a linear field exactly

struct Outcome {
  bool ok = false;
  Eigen::MatrixX3d u;
  std::string note;  // why there is no result
  double seconds = 0;
};

// One model on one problem; a mesh the model refuses or a solver failure is a note, not fatal.
Outcome solve(const std::string& m, const mesh::Problem& p, const models::ModelSettings& s) {
  Outcome out;
  const models::ModelEntry& e = registry::model_registry().at(m);
  if (!models::accepts(e, p.mesh)) {
    out.note = "box bricks only";
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  try {
    out.u = registry::model_registry().solve_linear(m, p, s).u;
    out.ok = true;
  } catch (const InputError& ex) {
    out.note = std::string("refused: ") + ex.what();
  } catch (const SolverError& ex) {
    out.note = std::string("solver failed: ") + ex.what();
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

CsvTable::Cell number(double v) {
  return std::isfinite(v) ? CsvTable::Cell(v) : CsvTable::Cell(std::string());
}

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

std::string sci(double v) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream os;
  os.setf(std::ios::scientific);
  os.precision(1);
  os << v;
  return os.str();
}

// Short form of a note for the Markdown tables.
std::string short_note(const std::string& note) {
  if (note == "box bricks only") return "box only";
  if (note.rfind("refused", 0) == 0) return "refused";
  return note.empty() ? "–" : "failed";
}

// The converged references of MacNeal-Harder and Cook sample the corners of a loaded face,
// where the traction's jump to the free faces makes the point values converge slowly (Q2 r3 of
// the cantilever still changes 1.1e-3): refined as far as the DOF budget allows, the last
// change reported rather than required.
fem_reference::ConvergenceOptions reference_options(const CommonOptions& o) {
  fem_reference::ConvergenceOptions co;
  co.tolerance = o.reference_tolerance;
  co.max_dofs = o.reference_max_dofs;
  co.require_converged = false;
  if (o.quick) co.steps = {{2, 0}};  // a smoke test: one Q2 solve on the coarse mesh
  return co;
}

struct Study {
  const CommonOptions& o;
  models::ModelSettings settings;
  std::vector<std::string> models;
  CsvTable csv{{"case", "model", "mesh", "quantity", "value", "reference", "ratio", "note"}};
  nlohmann::json runs = nlohmann::json::array();
  std::ostringstream md = {};
  std::vector<std::string> reference_changes = {};  // "<continuum> <load>: <last change>"
  std::map<std::string, std::string> notes = {};  // model -> first refusal message, for the report

  void row(const std::string& c, const std::string& m, const std::string& mesh,
           const std::string& q, double v, double ref, const std::string& note) {
    const double ratio = std::isfinite(v) && std::isfinite(ref) && ref != 0 ? v / ref : kNaN;
    // The CSV's note is the category; the messages are in verification.json (they hold commas).
    std::string category = note;
    if (note.rfind("refused", 0) == 0) category = "refused";
    if (note.rfind("solver failed", 0) == 0) category = "solver failed";
    std::replace(category.begin(), category.end(), ',', ';');
    csv.add({c, m, mesh, q, number(v), number(ref), number(ratio), category});
  }
  void record(const std::string& c, const std::string& m, const std::string& mesh,
              const Outcome& r) {
    nlohmann::json j = {{"case", c}, {"model", m}, {"mesh", mesh}, {"seconds", r.seconds}};
    if (!r.ok) {
      j["note"] = r.note;
      if (r.note.rfind("refused", 0) == 0 && !notes.count(m)) notes[m] = r.note;
    }
    runs.push_back(j);
  }
};

// ---- Patch tests -----------------------------------------------------------------------------

void patch_tests(Study& st, Progress& progress) {
  st.md << "## Patch tests\n\n"
        << "A homogeneous strain (each of the six states, size 1e-3) imposed on every boundary "
           "node of a 2x2x2 patch of the unit cube; the interior node is free. Entry: the "
           "largest error of the interior node over the six states, relative to the largest "
           "imposed displacement. Finite elements must reproduce the linear field (pass: below "
           "1e-10).\n\n| model | boxes of unequal sizes | distorted |\n|---|---|---|\n";
  for (const auto& m : st.models) {
    const bool must_pass = registry::model_registry().at(m).passes_patch_test;
    std::string cells[2];
    for (int k = 0; k < 2; ++k) {
      const PatchKind kind = k == 0 ? PatchKind::boxes : PatchKind::distorted;
      double worst = 0;
      std::string note;
      for (int state = 0; state < 6; ++state) {
        const mesh::Problem p = patch_problem(kind, state);
        const Outcome r = solve(m, p, st.settings);
        st.record("patch", m, patch_name(kind) + " " + strain_name(state), r);
        double err = kNaN;
        if (r.ok) {
          const Eigen::Matrix3d eps = patch_strain(state);
          double scale = 0;
          err = 0;
          const std::vector<int>& boundary = p.set("boundary").nodes;
          for (int n = 0; n < p.mesh.num_nodes(); ++n) {
            const Eigen::Vector3d exact = eps * p.mesh.nodes.row(n).transpose();
            scale = std::max(scale, exact.norm());
            if (!std::binary_search(boundary.begin(), boundary.end(), n))
              err = std::max(err, (r.u.row(n).transpose() - exact).norm());
          }
          err /= scale;
          worst = std::max(worst, err);
        } else {
          note = r.note;
        }
        st.row("patch", m, patch_name(kind), "max_error_" + strain_name(state), err, 0.0,
               r.ok && must_pass ? (err <= kPatchTolerance ? "pass" : "FAIL") : r.note);
      }
      cells[k] = note.empty() ? sci(worst) : short_note(note);
      if (note.empty() && must_pass) cells[k] += worst <= kPatchTolerance ? " pass" : " **FAIL**";
      progress.step("patch " + m + " " + patch_name(kind));
    }
    st.md << "| " << m << " | " << cells[0] << " | " << cells[1] << " |\n";
  }
  st.md << "\n";
}

// ---- Manufactured solution -------------------------------------------------------------------

void manufactured(Study& st, Progress& progress, const std::vector<int>& grids) {
  const ManufacturedSolution sol;
  st.md << "## Manufactured solution\n\n"
        << "u_i = A prod_d sin(k_id x_d + phi_id) on the unit cube (E = 1000 Pa, nu = 0.3), its "
           "body force, u exact on the boundary. Largest nodal error relative to max |u|, and "
           "the observed order log2(e_h / e_h/2) of the max and RMS nodal errors on the finest "
           "pair.\n\n| model |";
  for (int n : grids) st.md << " " << n << "^3 |";
  st.md << " order (max) | order (RMS) |\n|---|";
  for (size_t i = 0; i < grids.size() + 2; ++i) st.md << "---|";
  st.md << "\n";
  for (const auto& m : st.models) {
    std::vector<double> e_max, e_rms;
    std::string note;
    for (int n : grids) {
      const mesh::Problem p = manufactured_problem(sol, n);
      const Outcome r = solve(m, p, st.settings);
      st.record("manufactured", m, std::to_string(n) + "^3", r);
      double emax = kNaN, erms = kNaN;
      if (r.ok) {
        double scale = 0, sum = 0;
        emax = 0;
        for (int i = 0; i < p.mesh.num_nodes(); ++i) {
          const Eigen::Vector3d exact = sol.displacement(p.mesh.nodes.row(i).transpose());
          scale = std::max(scale, exact.norm());
          const double e = (r.u.row(i).transpose() - exact).norm();
          emax = std::max(emax, e);
          sum += e * e;
        }
        erms = std::sqrt(sum / p.mesh.num_nodes()) / scale;
        emax /= scale;
      } else if (note.empty()) {
        note = r.note;
      }
      e_max.push_back(emax);
      e_rms.push_back(erms);
      const std::string mesh = std::to_string(n) + "^3";
      st.row("manufactured", m, mesh, "max_error", emax, 0.0, r.note);
      st.row("manufactured", m, mesh, "rms_error", erms, 0.0, r.note);
      progress.step("manufactured " + m + " " + mesh);
    }
    double order_max = kNaN, order_rms = kNaN;
    for (size_t i = 1; i < grids.size(); ++i) {
      const std::string pair = std::to_string(grids[i - 1]) + "->" + std::to_string(grids[i]);
      const double h = std::log(double(grids[i]) / grids[i - 1]);
      order_max = std::log(e_max[i - 1] / e_max[i]) / h;
      order_rms = std::log(e_rms[i - 1] / e_rms[i]) / h;
      st.row("manufactured", m, pair, "order_max", order_max, kNaN, "");
      st.row("manufactured", m, pair, "order_rms", order_rms, kNaN, "");
    }
    st.md << "| " << m << " |";
    for (double e : e_max) st.md << " " << (std::isfinite(e) ? sci(e) : short_note(note)) << " |";
    st.md << " " << fixed(order_max, 2) << " | " << fixed(order_rms, 2) << " |\n";
  }
  st.md << "\n";
}

// ---- MacNeal-Harder --------------------------------------------------------------------------

// The converged reference's tip value for every mesh of the same continuum, sampled at that
// mesh's tip nodes: one reference per continuum (the 6x1x1 coarse mesh refined).
std::map<MhShape, double> mh_references(Study& st, MhLoad load, Progress& progress) {
  std::map<MhShape, double> out;
  const fem_reference::ConvergenceOptions co = reference_options(st.o);
  const std::vector<std::pair<MhShape, std::vector<MhShape>>> continua = {
      {MhShape::rectangular, {MhShape::rectangular, MhShape::trapezoidal, MhShape::cubic}},
      {MhShape::parallelogram, {MhShape::parallelogram}}};
  for (const auto& [coarse, shapes] : continua) {
    std::vector<mesh::Problem> ps;
    Eigen::Index rows = 0;
    for (MhShape s : shapes) {
      ps.push_back(macneal_harder_problem(s, load));
      rows += static_cast<Eigen::Index>(ps.back().set("tip").nodes.size());
    }
    Eigen::MatrixX3d samples(rows, 3);
    Eigen::Index r = 0;
    for (const auto& p : ps)
      for (int n : p.set("tip").nodes) samples.row(r++) = p.mesh.nodes.row(n);
    const fem_reference::ConvergedReference ref =
        fem_reference::converged_reference(macneal_harder_problem(coarse, load), samples, co);
    st.runs.push_back({{"case", "macneal-harder"},
                       {"reference", mh_shape_name(coarse)},
                       {"load", mh_load_name(load)},
                       {"table", ref.table_text()},
                       {"dofs", ref.solution.dofs},
                       {"final_change", ref.final_change}});
    r = 0;
    for (size_t i = 0; i < ps.size(); ++i) {
      Eigen::MatrixX3d u = Eigen::MatrixX3d::Zero(ps[i].mesh.num_nodes(), 3);
      for (int n : ps[i].set("tip").nodes) u.row(n) = ref.solution.u_at_points.row(r++);
      out[shapes[i]] = mh_tip_value(ps[i], load, u);
    }
    st.reference_changes.push_back(mh_shape_name(coarse) + " " + mh_load_name(load) + " " +
                                   sci(ref.final_change) + " at " +
                                   std::to_string(ref.solution.dofs) + " DOFs");
    progress.step("macneal-harder reference " + mh_shape_name(coarse) + " " + mh_load_name(load));
  }
  return out;
}

void macneal_harder(Study& st, Progress& progress) {
  const MhShape shapes[] = {MhShape::rectangular, MhShape::trapezoidal, MhShape::parallelogram,
                            MhShape::cubic};
  const MhLoad loads[] = {MhLoad::extension, MhLoad::in_plane_shear, MhLoad::out_of_plane_shear,
                          MhLoad::twist};
  std::map<std::pair<MhShape, MhLoad>, double> ref;
  for (MhLoad l : loads)
    for (const auto& [s, v] : mh_references(st, l, progress)) ref[{s, l}] = v;
  // ratio[model][shape][load] to the published value
  std::map<std::string, std::map<MhShape, std::map<MhLoad, std::string>>> cell;
  for (MhShape s : shapes)
    for (MhLoad l : loads)
      for (const auto& m : st.models) {
        const mesh::Problem p = macneal_harder_problem(s, l);
        const Outcome r = solve(m, p, st.settings);
        st.record("macneal-harder", m, mh_shape_name(s) + " " + mh_load_name(l), r);
        const double v = r.ok ? mh_tip_value(p, l, r.u) : kNaN;
        st.row("macneal-harder", m, mh_shape_name(s), mh_load_name(l), v, mh_theory(l), r.note);
        st.row("macneal-harder", m, mh_shape_name(s), mh_load_name(l) + " vs reference", v,
               ref[{s, l}], r.note);
        cell[m][s][l] = r.ok ? fixed(v / mh_theory(l), 3) : short_note(r.note);
        progress.step("macneal-harder " + m + " " + mh_shape_name(s) + " " + mh_load_name(l));
      }
  st.md << "## MacNeal-Harder straight cantilever\n\n"
        << "6.0 x 0.2 x 0.1, E = 1.0e7, nu = 0.30, clamped at x = 0, unit tip loads; 6x1x1 bricks "
           "(rectangular, trapezoidal, parallelogram) and 60x2x1 cubes. Entry: tip value / "
           "published theory (3.0e-5, 0.1081, 0.4321, 0.03208 rad). Extension, in-plane shear, "
           "out-of-plane shear, twist.\n\n";
  st.md << "| model | rectangular | trapezoidal | parallelogram | cubes 60x2x1 "
           "|\n|---|---|---|---|---|\n";
  const auto group = [&](const std::map<MhLoad, std::string>& c) {
    std::string s;
    for (MhLoad l : loads) s += (s.empty() ? "" : " / ") + c.at(l);
    return s;
  };
  {
    st.md << "| converged reference |";
    for (MhShape s : shapes) {
      std::map<MhLoad, std::string> c;
      for (MhLoad l : loads) c[l] = fixed(ref[{s, l}] / mh_theory(l), 3);
      st.md << " " << group(c) << " |";
    }
    st.md << "\n";
  }
  for (const auto& m : st.models) {
    st.md << "| " << m << " |";
    for (MhShape s : shapes) st.md << " " << group(cell[m][s]) << " |";
    st.md << "\n";
  }
  st.md << "\nThe converged reference (deal.II, the 6x1x1 mesh refined) changed at its last step "
           "by (fraction of max |u| at the tip nodes): ";
  for (size_t i = 0; i < st.reference_changes.size(); ++i)
    st.md << (i ? "; " : "") << st.reference_changes[i];
  st.md << ".\n\n";
}

// ---- Cook's membrane -------------------------------------------------------------------------

void cook(Study& st, Progress& progress, const std::vector<int>& sides) {
  fem_reference::ConvergenceOptions co = reference_options(st.o);
  // The thin slab (48 x 60 x 1) stalls ML-AMG's CG (Q3: residual 4.5e-6 after 1000
  // iterations); its quasi-2D fill keeps UMFPACK cheap. The corner value converges slowly
  // (from a 4x4x1 start, Q2 r2 changed 2e-4 but stayed 0.35 % below Q2 on 32x32x2): the
  // reference starts from 16x16x1 (Q3 r1 there, 198k DOFs, takes UMFPACK minutes).
  co.fem.direct_max_dofs = 300000;
  if (!st.o.quick) co.steps = {{2, 0}, {2, 1}};
  const mesh::Problem coarse = cook_problem(st.o.quick ? 4 : 16);
  Eigen::MatrixX3d samples(2, 3);
  samples << 48, 60, 0, 48, 60, 1;
  const fem_reference::ConvergedReference ref =
      fem_reference::converged_reference(coarse, samples, co);
  const double v_ref = 0.5 * (ref.solution.u_at_points(0, 1) + ref.solution.u_at_points(1, 1));
  st.runs.push_back({{"case", "cook"},
                     {"reference", st.o.quick ? "4x4x1, Q2" : "16x16x1 refined"},
                     {"table", ref.table_text()},
                     {"dofs", ref.solution.dofs},
                     {"final_change", ref.final_change}});
  progress.step("cook reference");
  st.md << "## Cook's membrane\n\n"
        << "Corners (0,0), (48,44), (48,60), (0,44), one brick through the unit thickness, E = 1, "
           "nu = 1/3, left edge clamped, unit shear on the right edge. Vertical displacement of "
           "the top-right corner; converged reference on the slab "
        << fixed(v_ref, 3) << " (last change " << sci(ref.final_change) << " at "
        << ref.solution.dofs << " DOFs)"
        << ", published plane-stress value " << fixed(kCookPublished, 2) << ".\n\n| model |";
  for (int n : sides) st.md << " " << n << " |";
  st.md << "\n|---|";
  for (size_t i = 0; i < sides.size(); ++i) st.md << "---|";
  st.md << "\n";
  for (const auto& m : st.models) {
    st.md << "| " << m << " |";
    for (int n : sides) {
      const mesh::Problem p = cook_problem(n);
      const Outcome r = solve(m, p, st.settings);
      const std::string mesh = std::to_string(n) + "x" + std::to_string(n) + "x1";
      st.record("cook", m, mesh, r);
      const double v = r.ok ? cook_corner_value(p, r.u) : kNaN;
      st.row("cook", m, mesh, "corner_uy", v, v_ref, r.note);
      st.row("cook", m, mesh, "corner_uy vs published", v, kCookPublished, r.note);
      st.md << " " << (r.ok ? fixed(v, 2) : short_note(r.note)) << " |";
      progress.step("cook " + m + " " + mesh);
    }
    st.md << "\n";
  }
  st.md << "\n";
}

// Cook's membrane at finite strain: the deal.II reference's Newton solver with the gallery's
// law, beside the gallery's published tip displacements.
void cook_finite_strain(Study& st, Progress& progress, const std::vector<int>& sides) {
  fem_reference::FemOptions fo;
  fo.direct_max_dofs = 300000;  // the thin slab stalls ML-AMG (see cook above)
  fem_reference::FiniteStrainOptions fs;
  fs.law = materials::HyperelasticLaw::decoupled_neo_hookean;
  Eigen::MatrixX3d point(1, 3);
  point.row(0) = kCookGalleryPoint.transpose();
  st.md << "## Cook's membrane at finite strain\n\n"
        << "The deal.II code gallery's case (mm geometry, 1 mm thick, mu = 422.5 kPa, nu = 0.3, "
           "decoupled neo-Hookean, 1 N dead shear load, plane strain): u_y (mm) at (48, 52) mm "
           "from the finite-strain reference, and the gallery's value.\n\n"
        << "| elements per edge | Q1 | gallery Q1 | Q2 | gallery Q2 |\n|---|---|---|---|---|\n";
  for (int n : sides) {
    const mesh::Problem p = cook_finite_strain_problem(n);
    const auto at = std::find(std::begin(kCookGallerySides), std::end(kCookGallerySides), n);
    const size_t k = static_cast<size_t>(at - std::begin(kCookGallerySides));
    const std::string mesh = std::to_string(n) + "x" + std::to_string(n) + "x1";
    st.md << "| " << n << " |";
    for (int degree : {1, 2}) {
      fo.degree = degree;
      const auto t0 = std::chrono::steady_clock::now();
      const fem_reference::FiniteStrainSolution r =
          fem_reference::solve_fem_finite_strain(p, fo, fs, point);
      const double v = 1e3 * r.fem.u_at_points(0, 1);
      const double gallery = at == std::end(kCookGallerySides)
                                 ? kNaN
                                 : (degree == 1 ? kCookGalleryQ1[k] : kCookGalleryQ2[k]);
      const std::string model = "fem-reference-q" + std::to_string(degree) + "-" + r.law;
      st.row("cook-finite-strain", model, mesh, "tip_uy_mm", v, gallery, "");
      st.runs.push_back(
          {{"case", "cook-finite-strain"},
           {"model", model},
           {"mesh", mesh},
           {"dofs", r.fem.dofs},
           {"newton_iterations", r.newton_iterations},
           {"load_increments", r.steps.size()},
           {"failed_increments", r.failures},
           {"solver", r.fem.solver},
           {"seconds",
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}});
      st.md << " " << fixed(v, 3) << " | " << fixed(gallery, 2) << " |";
      progress.step("cook finite strain Q" + std::to_string(degree) + " " + mesh);
    }
    st.md << "\n";
  }
  st.md << "\n";
}

}  // namespace

void run_verification(const CommonOptions& o) {
  std::filesystem::create_directories(o.out);
  Study st{o, {}, {}};
  st.settings = o.model_settings;
  st.models = o.models.empty() ? registry::model_registry().names() : o.models;
  registry::check_models(st.models, "--model");
  const std::vector<int> grids = o.quick ? std::vector<int>{4, 8} : std::vector<int>{4, 8, 16, 32};
  const std::vector<int> sides =
      o.quick ? std::vector<int>{2, 4, 8} : std::vector<int>{2, 4, 8, 16, 32};
  const std::vector<int> fs_sides =
      o.quick ? std::vector<int>{2, 4} : std::vector<int>{2, 4, 8, 16, 32};
  const int M = static_cast<int>(st.models.size());
  Progress progress("verification",
                    M * (2 + static_cast<int>(grids.size()) + 16 + static_cast<int>(sides.size())) +
                        9 + 2 * static_cast<int>(fs_sides.size()));

  st.md << "# Verification\n\n"
        << "Every registered model on the standard battery of brick elements, in its linear "
           "(infinitesimal) response. \"box only\": the model takes axis-aligned box bricks and "
           "refuses the mesh; \"refused\": the model rejects the bricks (e.g. an aspect ratio "
           "its springs cannot represent). Every number below is in verification.csv.\n\n";
  patch_tests(st, progress);
  manufactured(st, progress, grids);
  macneal_harder(st, progress);
  cook(st, progress, sides);
  cook_finite_strain(st, progress, fs_sides);
  if (!st.notes.empty()) {
    st.md << "## Refusals\n\n";
    for (const auto& [m, note] : st.notes) st.md << "- " << m << ": " << note << "\n";
    st.md << "\n";
  }

  st.csv.write(o.out + "/verification.csv");
  write_atomically(o.out + "/verification.md", [&](std::ostream& os) { os << st.md.str(); });
  nlohmann::json j = run_record("verification");
  j["options"] = options_json(o);
  j["inputs"] = {{"response", "linear (rest tangent)"},
                 {"patch_strain", kPatchStrain},
                 {"models", st.models},
                 {"manufactured_grids", grids},
                 {"cook_sides", sides},
                 {"patch",
                  "2x2x2 of the unit cube: boxes at x=0.4, y=0.55, z=0.35; distorted "
                  "interior node (0.41, 0.58, 0.37); E = 1000, nu = 0.3"},
                 {"macneal_harder", "6.0 x 0.2 x 0.1, E = 1e7, nu = 0.3"},
                 {"cook", "E = 1, nu = 1/3, thickness 1"},
                 {"cook_finite_strain",
                  "deal.II code gallery: mm geometry, thickness 1 mm, mu = 422.5 kPa, nu = 0.3, "
                  "decoupled neo-Hookean, 1 N dead traction, plane strain; u_y at (48, 52) mm"},
                 {"cook_finite_strain_sides", fs_sides}};
  j["inputs"].update(st.settings.json(registry::model_registry().options()));
  j["runs"] = st.runs;
  write_json(o.out + "/verification.json", j);
}

}  // namespace mssfem::experiments
