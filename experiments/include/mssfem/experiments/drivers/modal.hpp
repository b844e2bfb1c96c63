#pragma once
// The modal study: natural frequencies and mode shapes of every registered model on the
// cantilever of the `cantilever` study (0.4 x 0.1 x 0.1 m, x = 0 clamped, E = 1000 Pa,
// nu = 0.3, rho = 1 kg/m^3, no load), against a converged deal.II modal reference (consistent
// mass, refined until the 12 lowest frequencies change by < 0.05 %). Each model mode is matched
// to the reference mode of highest modal assurance criterion (MAC) at the model's nodes;
// model modes below the 12th reference frequency that match none, and every zero-frequency
// mechanism, are spurious and are named by the field they carry (the bricks' twist patterns,
// other hourglass patterns; "zero-" for a mechanism).
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/models/registry.hpp"

namespace mssfem::experiments {

inline constexpr int kReferenceModes = 12;  ///< reference modes every model is compared with
inline constexpr double kMinMac = 0.5;      ///< below this a model mode matches no reference mode

/// The cantilever [0,0.4]x[0,0.1]x[0,0.1] m in n bricks, x = 0 clamped, no load, rho = 1.
mesh::Problem modal_cantilever(const mesh::Resolution& n, double E, double nu);

/// What the modal and transient studies read from the common options.
struct CantileverStudyInputs {
  double E = 1000.0, nu = 0.3;      ///< Pa, dimensionless (--E, --nu)
  models::ModelSettings settings;   ///< the models' own options (--corrective, --mc-base, ...)
  std::vector<std::string> models;  ///< --model, checked; default every registered model
  /// --resolutions; default 4x1x1, 8x2x2, 16x4x4, 32x8x8 (--quick: the first two)
  std::vector<mesh::Resolution> resolutions;
};
CantileverStudyInputs cantilever_study_inputs(const CommonOptions& o);

/// "8x2x2".
std::string resolution_label(const mesh::Resolution& r);

/// Rotates each cluster of degenerate modes (frequencies within rel_gap of the cluster's first)
/// to the orthonormal basis that diagonalises its y-displacement content sum_n phi_a,y phi_b,y:
/// a square section's pair of bending modes becomes one y and one z bending mode, so that a
/// model's pair and the reference's are compared axis by axis. `shapes` is 3N by k (flat,
/// node-major), M-orthonormal columns; an orthogonal rotation keeps them so.
void align_degenerate_modes(const Eigen::VectorXd& frequency_hz, Eigen::MatrixXd& shapes,
                            double rel_gap = 1e-6);

/// The family of a beam mode (beam along x; cross-sections the node planes x = const):
/// "bending-y", "bending-z", "axial" or "torsion" when that part (the section-mean u_y, u_z, u_x
/// or the rotation about the section's centre) carries most of sum |u|^2, else "other".
std::string mode_family(const mesh::HexMesh& mesh, const Eigen::VectorXd& shape);

/// The field of a spurious mode on a grid mesh (HexMesh::ijk set): "twist" when most of it is a
/// smooth envelope of the bricks' twist patterns u_x (-1)^(j+k), u_y (-1)^(i+k), u_z (-1)^(i+j)
/// (i, j, k the node's lattice index), "hourglass" when most of it is one of the other 9
/// component x sign patterns, else "smooth"; "unknown" without lattice indices.
std::string spurious_field(const mesh::HexMesh& mesh, const Eigen::VectorXd& shape);

/// Clusters of degenerate modes: [first, last) index ranges of ascending frequencies, each
/// mode within rel_gap of its cluster's first (a square section's bending pairs).
std::vector<std::pair<int, int>> degenerate_clusters(const Eigen::VectorXd& frequency_hz,
                                                     double rel_gap = 1e-6);

/// MAC of `shape` with the span of ref's columns [first, last): |Q^T phi|^2 / |phi|^2, Q an
/// orthonormal basis of the span; the standard MAC for one column. A degenerate reference
/// pair is matched as the subspace it is (any rotation of it is an equally valid reference):
/// a model whose bending modes turn to the section's diagonals still matches it.
double subspace_mac(const Eigen::VectorXd& shape, const Eigen::MatrixXd& ref, int first, int last);

struct ModeMatch {
  int ref_mode = 0;  ///< 1-based first mode of the best reference cluster, 0 if MAC < kMinMac
  double mac = 0;    ///< subspace MAC with that cluster
};
/// The reference cluster (columns of `ref`, same nodes) of highest subspace MAC with `shape`.
ModeMatch best_match(const Eigen::VectorXd& shape, const Eigen::MatrixXd& ref,
                     const std::vector<std::pair<int, int>>& clusters);

/// Every model mode (columns of `shapes`, frequencies ascending) matched to a reference mode:
/// the cluster of best subspace MAC, and within it the cluster's modes in order (the first
/// model mode matched to a pair takes its first mode, the next one the second; further ones the
/// mode of highest MAC). Modes below `zero_hz` are mechanisms and match nothing (ref_mode 0).
std::vector<ModeMatch> match_modes(const Eigen::VectorXd& frequency_hz,
                                   const Eigen::MatrixXd& shapes, const Eigen::MatrixXd& ref,
                                   const std::vector<std::pair<int, int>>& clusters,
                                   double zero_hz);

/// `mssfem modal`: modal.csv, modal_reference.csv, modal.md, modal.json and, with node files,
/// modal_<model>[-<mass>]_<res>.vtu (model and reference shapes at the model's nodes).
void run_modal(const CommonOptions& o);

}  // namespace mssfem::experiments
