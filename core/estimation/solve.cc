#include "core/estimation/solve.h"

#include <ceres/solver.h>

#include "core/common/error.h"

namespace panoptes::estimation {

void SolveOrThrow(ceres::Problem& problem, ceres::LinearSolverType linear_solver, const std::string& source,
                  int max_iterations, double tolerance) {
  ceres::Solver::Options so;
  so.linear_solver_type = linear_solver;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = so.gradient_tolerance = so.parameter_tolerance = tolerance;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) throw NumericalError(source, "the Ceres solve failed: " + summary.message);
}

}  // namespace panoptes::estimation
