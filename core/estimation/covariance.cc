#include "core/estimation/covariance.h"

#include <sstream>

#include <ceres/covariance.h>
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
  PANOPTES_CHECK(options.IsValid(&why));
  CovarianceResult out;
  out.residuals = problem.NumResiduals();
  std::vector<double*> all;
  problem.GetParameterBlocks(&all);
  for (double* b : all)
    if (!problem.IsParameterBlockConstant(b)) {
      const ceres::Manifold* m = problem.GetManifold(b);
      out.free_parameters += m ? m->TangentSize() : problem.ParameterBlockSize(b);
    }
  const int dof = out.residuals - out.free_parameters;
  if (dof <= 0) {
    std::ostringstream os;
    os << "no redundancy: " << out.residuals << " residuals for " << out.free_parameters << " free parameters";
    out.message = os.str();
    return out;
  }
  if (options.scale_by_residual_variance) {
    double cost = 0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    out.residual_variance = 2 * cost / dof;
  }
  ceres::Covariance::Options co;
  // Dense SVD detects rank deficiency reliably; the problems here have at most a few hundred
  // free parameters.
  co.algorithm_type = ceres::DENSE_SVD;
  co.min_reciprocal_condition_number = options.min_reciprocal_condition_number;
  co.null_space_rank = 0;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (size_t i = 0; i < blocks.size(); ++i)
    for (size_t j = i; j < blocks.size(); ++j) pairs.emplace_back(blocks[i], blocks[j]);
  if (!cov.Compute(pairs, &problem)) {
    out.message = "the covariance is singular: some parameter is not determined by the data (J^T J rank-deficient)";
    return out;
  }
  if (options.tangent_space) {
    int n = 0;
    for (const double* b : blocks) {
      out.offsets.push_back(n);
      n += problem.ParameterBlockTangentSize(const_cast<double*>(b));
    }
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(n, n);
    if (!cov.GetCovarianceMatrixInTangentSpace(blocks, C.data())) {
      out.message = "the tangent-space covariance could not be assembled";
      return out;
    }
    out.matrix = C * out.residual_variance;
    out.ok = out.matrix.allFinite();
    if (!out.ok) out.message = "the covariance is not finite";
    return out;
  }
  int n = 0;
  for (const double* b : blocks) {
    out.offsets.push_back(n);
    n += problem.ParameterBlockSize(const_cast<double*>(b));
  }
  out.matrix.setZero(n, n);
  for (size_t i = 0; i < blocks.size(); ++i)
    for (size_t j = i; j < blocks.size(); ++j) {
      const int ni = problem.ParameterBlockSize(const_cast<double*>(blocks[i]));
      const int nj = problem.ParameterBlockSize(const_cast<double*>(blocks[j]));
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(ni, nj);
      cov.GetCovarianceBlock(blocks[i], blocks[j], C.data());
      out.matrix.block(out.offsets[i], out.offsets[j], ni, nj) = C * out.residual_variance;
      out.matrix.block(out.offsets[j], out.offsets[i], nj, ni) = C.transpose() * out.residual_variance;
    }
  if (!out.matrix.allFinite()) {
    out.message = "the covariance is not finite";
    return out;
  }
  out.ok = true;
  return out;
}

}  // namespace panoptes::estimation
