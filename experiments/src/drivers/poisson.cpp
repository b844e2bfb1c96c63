// Study `poisson`: every model across Poisson's ratio up to near incompressibility, where the
// 8-node brick FEM locks and the MSS claims any nu. Each (case, nu) is a structural study of its
// own (its converged reference, its JSON in poisson/<case>_nu<nu>/); poisson.csv gathers them.
#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::experiments {

void run_poisson(const CommonOptions& o) {
  std::filesystem::create_directories(o.out);
  std::vector<double> nus = {0, 0.2, 0.3, 0.4, 0.45, 0.49};
  // At nu = 0.499 the displacement-based Q2/Q3 reference needs more than 1e6 DOFs and about 15
  // minutes per case to converge: only with `all`.
  if (o.all) nus.push_back(0.499);
  if (o.quick) nus = {0.3, 0.49};
  struct Case {
    std::string name;
    std::function<StructuralSpec(const CommonOptions&)> spec;
    std::vector<mesh::Resolution> resolutions;
    std::string reference_mesh;  ///< the reference refines this coarse mesh
  };
  const std::vector<Case> cases = {{"cantilever", cantilever_spec,
                                    o.quick ? std::vector<mesh::Resolution>{{4, 1, 1}, {8, 2, 2}}
                                            : std::vector<mesh::Resolution>{{16, 4, 4}, {32, 8, 8}},
                                    "4x1x1"},
                                   {"shear-beam", shear_beam_spec,
                                    o.quick ? std::vector<mesh::Resolution>{{2, 2, 6}}
                                            : std::vector<mesh::Resolution>{{8, 8, 24}},
                                    "2x2x6"}};
  // From nu = 0.49 on, the displacement-based reference converges slowly (at 0.49, 421k Q2 DOFs
  // and 170 s for 0.1 % on the cantilever), while the locking errors it must resolve are 10-90 %:
  // there it is converged to 1 % (kNearIncompressibleTolerance), elsewhere to the study's
  // tolerance (0.1 % by default).
  constexpr double kNearIncompressible = 0.49, kNearIncompressibleTolerance = 1e-2;

  CsvTable table({"study", "nu", "model", "resolution", "nodes", "mean_rel", "sd_rel", "max_rel",
                  "mean_nrm", "sd_nrm", "max_nrm", "solve_s"});
  nlohmann::json runs = nlohmann::json::array();
  for (const Case& c : cases)
    for (double nu : nus) {
      CommonOptions sub = o;
      sub.nu = nu;
      sub.resolutions = c.resolutions;
      sub.node_files = false;
      sub.large_load = false;
      sub.out = o.out + "/poisson/" + c.name + "_nu" + format_number(nu);
      if (nu >= kNearIncompressible)
        sub.reference_tolerance = std::max(o.reference_tolerance, kNearIncompressibleTolerance);
      StructuralSpec spec = c.spec(sub);
      spec.reference_resolution = c.reference_mesh;
      nlohmann::json run = {{"study", c.name},
                            {"nu", nu},
                            {"reference_tolerance", sub.reference_tolerance},
                            {"record", sub.out + "/" + spec.name + ".json"}};
      try {
        const CsvTable rows = run_structural(spec, sub);
        for (size_t r = 0; r < rows.rows(); ++r) {
          std::vector<CsvTable::Cell> row = {c.name, nu};
          for (const auto& cell : rows.row(r)) row.push_back(cell);
          table.add(std::move(row));
        }
      } catch (const SolverError& e) {
        // A reference or a model that fails at one nu is recorded; the other nu still run.
        run["failed"] = e.what();
        std::fprintf(stderr, "poisson: %s at nu = %s failed: %s\n", c.name.c_str(),
                     format_number(nu).c_str(), e.what());
      }
      runs.push_back(run);
    }
  table.write(o.out + "/poisson.csv");
  nlohmann::json j = run_record("poisson");
  j["options"] = options_json(o);
  std::vector<nlohmann::json> case_list;
  for (const Case& c : cases) {
    std::vector<std::string> res;
    for (const auto& r : c.resolutions)
      res.push_back(std::to_string(r[0]) + "x" + std::to_string(r[1]) + "x" + std::to_string(r[2]));
    case_list.push_back({{"study", c.name}, {"resolutions", res}});
  }
  j["inputs"] = {{"nu", nus}, {"cases", case_list}};
  j["runs"] = runs;
  write_json(o.out + "/poisson.json", j);
}

}  // namespace mssfem::experiments
