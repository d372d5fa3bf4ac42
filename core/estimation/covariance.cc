#include "core/estimation/covariance.h"

#include <sstream>

#include <map>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <ceres/crs_matrix.h>
#include <ceres/manifold.h>

#include "core/common/error.h"

namespace panoptes::estimation {

bool CovarianceOptions::IsValid(std::string* why) const {
  if (min_reciprocal_condition_number > 0 && min_reciprocal_condition_number < 1) return true;
  if (why) {
    std::ostringstream os;
    os << "min_reciprocal_condition_number = " << min_reciprocal_condition_number << " must be in (0, 1)";
    *why = os.str();
  }
  return false;
}

CovarianceResult EstimateCovariance(ceres::Problem& problem, const std::vector<const double*>& blocks,
                                    const CovarianceOptions& options) {
  std::string why;
  PANOPTES_CHECK_MSG(options.IsValid(&why), why);
  CovarianceResult out;
  out.residuals = problem.NumResiduals();
  // The free blocks in the order the residual blocks first use them, and their tangent
  // columns. ceres::Covariance (and Problem::GetParameterBlocks) order blocks by their
  // addresses, so the sums, and the last digits of every covariance, followed the heap layout;
  // the order of the residuals does not.
  std::vector<ceres::ResidualBlockId> residual_blocks;
  problem.GetResidualBlocks(&residual_blocks);
  std::vector<double*> active, of_residual;
  std::map<const double*, int> column;
  for (const auto rb : residual_blocks) {
    problem.GetParameterBlocksForResidualBlock(rb, &of_residual);
    for (double* b : of_residual)
      if (!problem.IsParameterBlockConstant(b) && column.emplace(b, out.free_parameters).second) {
        active.push_back(b);
        out.free_parameters += problem.ParameterBlockTangentSize(b);
      }
  }
  const int dof = out.residuals - out.free_parameters;
  if (dof <= 0) {
    std::ostringstream os;
    os << "no redundancy: " << out.residuals << " residuals for " << out.free_parameters << " free parameters";
    out.message = os.str();
    return out;
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = active;
  eo.num_threads = 1;
  double cost = 0;
  ceres::CRSMatrix crs;
  problem.Evaluate(eo, &cost, nullptr, nullptr, &crs);
  if (options.scale_by_residual_variance) out.residual_variance = 2 * cost / dof;
  // J^T J from the sparse Jacobian (tangent space), then its eigen-decomposition: the
  // pseudo-inverse over the determined directions; a direction below the accepted condition
  // number is a parameter the data do not determine.
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(crs.values.size());
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[size_t(r)]; k < crs.rows[size_t(r) + 1]; ++k) t.emplace_back(r, crs.cols[size_t(k)], crs.values[size_t(k)]);
  Eigen::SparseMatrix<double> J(crs.num_rows, crs.num_cols);
  J.setFromTriplets(t.begin(), t.end());
  const Eigen::MatrixXd JtJ = Eigen::MatrixXd(Eigen::SparseMatrix<double>(J.transpose() * J));
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(JtJ);
  if (eig.info() != Eigen::Success || !(eig.eigenvalues().maxCoeff() > 0)) {
    out.message = "the covariance could not be computed (J^T J eigen-decomposition failed)";
    return out;
  }
  const Eigen::VectorXd& lambda = eig.eigenvalues();  // ascending
  if (!(lambda(0) / lambda(lambda.size() - 1) >= options.min_reciprocal_condition_number)) {
    out.message = "the covariance is singular: some parameter is not determined by the data (J^T J rank-deficient)";
    return out;
  }
  const Eigen::MatrixXd& V = eig.eigenvectors();
  const Eigen::MatrixXd full = V * lambda.cwiseInverse().asDiagonal() * V.transpose() * out.residual_variance;

  // The requested blocks: tangent rows as they are, or lifted to ambient coordinates through
  // each manifold's Plus Jacobian at the solution (zero where it holds a parameter constant).
  std::vector<Eigen::MatrixXd> lift;  // ambient (or tangent) x tangent, per requested block
  int n = 0;
  for (const double* b : blocks) {
    double* pb = const_cast<double*>(b);
    const int tangent = problem.ParameterBlockTangentSize(pb), ambient = problem.ParameterBlockSize(pb);
    Eigen::MatrixXd L;
    if (options.tangent_space || !problem.GetManifold(pb)) {
      L = Eigen::MatrixXd::Identity(options.tangent_space ? tangent : ambient, tangent);
    } else {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> P(ambient, tangent);
      problem.GetManifold(pb)->PlusJacobian(b, P.data());
      L = P;
    }
    out.offsets.push_back(n);
    n += int(L.rows());
    lift.push_back(std::move(L));
  }
  out.matrix.setZero(n, n);
  for (size_t i = 0; i < blocks.size(); ++i)
    for (size_t j = 0; j < blocks.size(); ++j) {
      const auto ci = column.find(blocks[i]), cj = column.find(blocks[j]);
      if (ci == column.end() || cj == column.end()) continue;  // a constant block: zero
      out.matrix.block(out.offsets[i], out.offsets[j], lift[i].rows(), lift[j].rows()) =
          lift[i] * full.block(ci->second, cj->second, lift[i].cols(), lift[j].cols()) * lift[j].transpose();
    }
  if (!out.matrix.allFinite()) {
    out.message = "the covariance is not finite";
    return out;
  }
  out.ok = true;
  return out;
}

}  // namespace panoptes::estimation
