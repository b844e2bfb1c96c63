// AMG-preconditioned CG for large MSS static solves (Trilinos ML through Epetra, serial).
#include <Epetra_CrsMatrix.h>
#include <Epetra_Map.h>
#include <Epetra_MpiComm.h>
#include <Epetra_MultiVector.h>
#include <Epetra_Vector.h>
#include <ml_MultiLevelPreconditioner.h>
#include <mpi.h>

#include <Teuchos_ParameterList.hpp>
#include <cmath>
#include <memory>
#include <vector>

#include "mssfem/experiments/bench.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::experiments {
namespace {

using mss::SparseMatrix;
using RowMajor = Eigen::SparseMatrix<double, Eigen::RowMajor>;

class MlAmgCg final : public mss::ExternalLinearSolver {
 public:
  /// maxit = 0: solve() is one V-cycle (a fixed linear preconditioner for the outer GMRES).
  MlAmgCg(const Eigen::MatrixX3d& pos, double rtol, int maxit)
      : pos_(pos), rtol_(rtol), maxit_(maxit) {
    int init = 0;
    MPI_Initialized(&init);
    if (!init) MPI_Init(nullptr, nullptr);
    comm_ = std::make_unique<Epetra_MpiComm>(MPI_COMM_SELF);
  }
  ~MlAmgCg() override {
    prec_.reset();
    mat_.reset();
  }
  std::string name() const override { return maxit_ == 0 ? "ml-amg" : "ml-amg-cg"; }
  int last_iterations() const override { return iterations_; }
  bool is_linear() const override { return maxit_ == 0; }

  void factor(const SparseMatrix& A) override {
    if (maxit_ > 0) A_ = A;  // for the CG products (symmetric: CSC viewed as CSR)
    // A is symmetric (the quasi-Newton matrix): its CSC columns are CSR rows.
    const int n = static_cast<int>(A.rows());
    prec_.reset();
    mat_.reset();
    map_ = std::make_unique<Epetra_Map>(n, 0, *comm_);
    std::vector<int> counts(static_cast<size_t>(n));
    for (int c = 0; c < n; ++c)
      counts[static_cast<size_t>(c)] = A.outerIndexPtr()[c + 1] - A.outerIndexPtr()[c];
    mat_ = std::make_unique<Epetra_CrsMatrix>(Copy, *map_, counts.data(), true);
    for (int c = 0; c < n; ++c) {
      const int k = A.outerIndexPtr()[c];
      mat_->InsertGlobalValues(c, counts[static_cast<size_t>(c)], A.valuePtr() + k,
                               const_cast<int*>(A.innerIndexPtr() + k));
    }
    mat_->FillComplete();
    // Six rigid-body modes of the free DOFs.
    null_.assign(static_cast<size_t>(6) * static_cast<size_t>(n), 0.0);
    Eigen::Vector3d mean = pos_.colwise().mean().transpose();
    for (int i = 0; i < n; ++i) {
      const int comp = i % 3;
      const Eigen::Vector3d p = pos_.row(i).transpose() - mean;
      null_[static_cast<size_t>(comp) * n + i] = 1.0;  // translations
      // rotations about x, y, z: u = e_axis x p
      const double rx[3] = {0, -p.z(), p.y()}, ry[3] = {p.z(), 0, -p.x()},
                   rz[3] = {-p.y(), p.x(), 0};
      null_[3 * static_cast<size_t>(n) + i] = rx[comp];
      null_[4 * static_cast<size_t>(n) + i] = ry[comp];
      null_[5 * static_cast<size_t>(n) + i] = rz[comp];
    }
    Teuchos::ParameterList list;
    ML_Epetra::SetDefaults("SA", list);
    list.set("ML output", 0);
    list.set("PDE equations", 3);
    list.set("null space: type", "pre-computed");
    list.set("null space: dimension", 6);
    list.set("null space: vectors", null_.data());
    list.set("aggregation: threshold", 1e-4);
    list.set("smoother: type", "Chebyshev");
    list.set("smoother: sweeps", 2);
    list.set("coarse: max size", 2000);
    prec_ = std::make_unique<ML_Epetra::MultiLevelPreconditioner>(*mat_, list, true);
  }

  Eigen::VectorXd solve(const Eigen::VectorXd& b) override {
    const Eigen::Index n = b.size();
    const auto precondition = [&](const Eigen::VectorXd& in, Eigen::VectorXd& out) {
      Epetra_Vector vin(View, *map_, const_cast<double*>(in.data()));
      Epetra_Vector vout(View, *map_, out.data());
      prec_->ApplyInverse(vin, vout);
    };
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    if (maxit_ == 0) {  // one V-cycle: no CG work vectors
      precondition(b, x);
      iterations_ = 1;
      return x;
    }
    const Eigen::Map<const RowMajor> Ar(A_.rows(), A_.cols(), A_.nonZeros(), A_.outerIndexPtr(),
                                        A_.innerIndexPtr(), A_.valuePtr());
    Eigen::VectorXd r = b, z(n), p(n), q(n);
    const double bn = b.norm();
    iterations_ = 0;
    if (bn == 0) return x;
    precondition(r, z);
    p = z;
    double rz = r.dot(z);
    for (int it = 1; it <= maxit_; ++it) {
      q.noalias() = Ar * p;
      const double alpha = rz / p.dot(q);
      x += alpha * p;
      r -= alpha * q;
      iterations_ = it;
      if (r.norm() <= rtol_ * bn) return x;
      precondition(r, z);
      const double rz_new = r.dot(z);
      p = z + (rz_new / rz) * p;
      rz = rz_new;
    }
    throw SolverError("ML-AMG CG: no convergence in " + std::to_string(maxit_) + " iterations");
  }

 private:
  Eigen::MatrixX3d pos_;
  double rtol_;
  int maxit_;
  int iterations_ = 0;
  std::unique_ptr<Epetra_MpiComm> comm_;
  std::unique_ptr<Epetra_Map> map_;
  std::unique_ptr<Epetra_CrsMatrix> mat_;
  std::unique_ptr<ML_Epetra::MultiLevelPreconditioner> prec_;
  std::vector<double> null_;
  SparseMatrix A_;
};

}  // namespace

std::shared_ptr<mss::ExternalLinearSolver> make_ml_amg_cg(const Eigen::MatrixX3d& free_positions,
                                                          double rtol, int max_iterations) {
  if (max_iterations < 1) throw InputError("make_ml_amg_cg: max_iterations must be >= 1");
  return std::make_shared<MlAmgCg>(free_positions, rtol, max_iterations);
}

std::shared_ptr<mss::ExternalLinearSolver> make_ml_amg_vcycle(
    const Eigen::MatrixX3d& free_positions) {
  return std::make_shared<MlAmgCg>(free_positions, 0.0, 0);
}

}  // namespace mssfem::experiments
