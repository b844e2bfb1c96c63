// Study `poisson`: every model across Poisson's ratio up to near incompressibility, where the
// 8-node brick FEM locks and the MSS claims any nu. Each (case, nu) is a structural study of its
// own (its converged reference, its JSON in poisson/<case>_nu<nu>/); poisson.csv gathers them.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "mssfem/experiments/progress.hpp"
#include "mssfem/experiments/results.hpp"
#include "mssfem/experiments/studies.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::experiments {

void run_poisson(const CommonOptions& o) {
  std::filesystem::create_directories(o.out);
  const std::vector<double> nus =
      o.quick ? std::vector<double>{0.3, 0.49} : std::vector<double>{0, 0.2, 0.3, 0.4, 0.45, 0.49, 0.499};
  struct Case {
    std::string name;
    std::function<StructuralSpec(const CommonOptions&)> spec;
    std::vector<mesh::Resolution> resolutions;
  };
  const std::vector<Case> cases = {
      {"cantilever", cantilever_spec,
       o.quick ? std::vector<mesh::Resolution>{{4, 1, 1}, {8, 2, 2}}
               : std::vector<mesh::Resolution>{{16, 4, 4}, {32, 8, 8}}},
      {"shear-beam", shear_beam_spec,
       o.quick ? std::vector<mesh::Resolution>{{2, 2, 6}} : std::vector<mesh::Resolution>{{8, 8, 24}}}};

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
      const StructuralSpec spec = c.spec(sub);
      nlohmann::json run = {{"study", c.name}, {"nu", nu}, {"record", sub.out + "/" + spec.name + ".json"}};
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
