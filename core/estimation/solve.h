// One Ceres solve with the back-end's settings (tight tolerances: calibrations are small
// problems whose covariance is read at the optimum), a failure raised as NumericalError naming
// the calibration.
#pragma once

#include <string>

#include <ceres/problem.h>
#include <ceres/types.h>

namespace panoptes::estimation {

void SolveOrThrow(ceres::Problem& problem, ceres::LinearSolverType linear_solver, const std::string& source,
                  int max_iterations = 100, double tolerance = 1e-12);

}  // namespace panoptes::estimation
