#pragma once
#include "standcal/estimator/guaranteed_solver.hpp"

namespace standcal::estimator {
std::unique_ptr<GuaranteedSolver> MakeClpSolver(const SolverOptions& options);
std::unique_ptr<GuaranteedSolver> MakeIpoptSolver(const SolverOptions& options);
std::unique_ptr<GuaranteedSolver> MakeFastSolver(const SolverOptions& options);
}  // namespace standcal::estimator
