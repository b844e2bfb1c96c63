#pragma once
// The phases of `mssfem simulate` (simulate.cpp sets the body in motion, simulate_frames.cpp
// writes what it does): the voxelized body, its node sets, the motion, the frames and the record.
#include <Eigen/Core>
#include <chrono>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "mssfem/experiments/drivers/simulate.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/skin.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"

namespace mssfem::experiments::simulate_run {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
std::string fmt(double v, int prec = 4);

/// The surface voxelized into bricks: the triangle surface in m (after Scale), its bounding
/// box, the grid and the brick mesh.
struct Body {
  std::string source;  ///< the surface file, or "in-memory surface"
  mesh::TriangleSurface surface;
  Eigen::Vector3d lo, hi, ext;  ///< bounding box corners and extent, m
  mesh::VoxelGrid grid;
  mesh::HexMesh mesh;
};

/// The brick nodes held at rest and the ones dragged (sorted node indices).
struct NodeSets {
  std::vector<int> fixed, dragged;
};

/// The motion to integrate: driven DOFs, load, options (callback not yet set) and the frame
/// spacing in steps.
struct Motion {
  mss::DynamicsProblem problem;
  mss::DynamicsOptions options;
  int every = 1;
};

/// "[lo] - [hi]; ..." and the coordinates' unit (messages and the record).
std::string describe_boxes(const std::vector<NodeBox>& boxes, bool relative);

/// Receives every step of the motion: the energy table, the .vtu/.vtp series, the frames'
/// positions for rendering and the run's maxima (into the SimulateResult).
class FrameWriter {
 public:
  FrameWriter(const SimulateSpec& spec, const Body& body, const NodeSets& sets,
              const mesh::SkinBinding& skin, const std::filesystem::path& out, int every,
              SimulateResult& res, Progress& prog);
  /// The callback of mss::simulate (always true: the run goes to its end).
  bool step(const mss::DynamicsState& st);
  /// The .pvd series and the energy table, after the last step.
  void finish(const mss::DynamicsResult& dr);
  /// PNG frames and the contact sheet (spec.render).
  void render();
  int frames() const { return frame_; }

 private:
  void write_frame(const mss::DynamicsState& st);
  void note(const mss::DynamicsState& st, double umax);

  const SimulateSpec& spec_;
  const Body& body_;
  const NodeSets& sets_;
  const mesh::SkinBinding& skin_;
  std::filesystem::path out_;
  int every_ = 1, steps_ = 0;
  SimulateResult& res_;
  Progress& prog_;
  CsvTable energy_csv_;
  Eigen::MatrixXd set_flag_;  ///< #N by 1: 0 free, 1 fixed, 2 dragged
  std::vector<std::pair<double, std::string>> brick_pvd_, skin_pvd_;
  RenderScene scene_;
  double e0_ = 0, emax_ = 0, balance_max_ = 0;
  Clock::time_point t_sim_ = Clock::now(), last_note_ = Clock::now();
  int frame_ = 0;
};

/// <Name>.json: the fully resolved inputs (model and its options included), the surface, the
/// voxelizer's and the mesh's figures and the run's.
void write_record(const SimulateSpec& spec, const Body& body, const mss::DynamicsResult& dr,
                  const mesh::SkinBinding& skin, const SimulateResult& res,
                  const std::filesystem::path& out);

}  // namespace mssfem::experiments::simulate_run
