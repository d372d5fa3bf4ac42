// Covariance of a solved Ceres problem, in one place for every calibration: the inverse of
// J^T J at the optimum (its columns in the order the residuals use the blocks: independent of
// where the blocks live in memory), scaled by the residual variance
// sigma^2 = |r|^2 / (residuals - free parameters) (Hartley & Zisserman 5.1.3), so it holds when
// the residuals are not in units of their true noise. A rank-deficient problem (a parameter the
// data do not determine) is a reported failure, never silent NaN.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <ceres/problem.h>

namespace panoptes::estimation {

struct CovarianceOptions {
  // Scale by the residual variance estimated from the fit (true), or take the residuals as
  // already whitened by their known noise (false).
  bool scale_by_residual_variance = true;
  // Smallest reciprocal condition number of J^T J accepted (as ceres::Covariance::Options).
  double min_reciprocal_condition_number = 1e-14;
  // Return the covariance in the blocks' tangent spaces (a pose block: [rotation, translation]
  // of its manifold's Plus, PoseBlock; a subset manifold: its free parameters), not ambient.
  bool tangent_space = false;

  bool IsValid(std::string* why) const;
};

struct CovarianceResult {
  bool ok = false;
  std::string message;          // why not, when !ok
  double residual_variance = 1; // sigma^2 the covariance was scaled by
  int residuals = 0, free_parameters = 0;
  // Joint covariance of the requested blocks in their ambient coordinates (or tangent, as
  // asked), in the order given; zero rows / columns for parameters a manifold holds constant.
  Eigen::MatrixXd matrix;
  std::vector<int> offsets;  // row of each block in `matrix`
};

// The problem must have been solved. Blocks are pointers to parameter blocks of `problem`.
CovarianceResult EstimateCovariance(ceres::Problem& problem, const std::vector<const double*>& blocks,
                                    const CovarianceOptions& options);

}  // namespace panoptes::estimation
