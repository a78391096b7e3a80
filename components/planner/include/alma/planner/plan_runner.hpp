#pragma once
/// `alma plan`: the MPC in closed loop against the planner's own model (the thesis' "whole-body planner" runs,
/// no Bullet). The plant integrates the planner's continuous dynamics with RK4 at `plant_step`, applying the plan's
/// feedback policy u = u_k + K_k (x - x_k); the MPC re-plans at `mpc_rate` with real-time iterations.
#include "alma/planner/mpc.hpp"
#include "alma/planner/scenario.hpp"

#include <string>
#include <vector>

namespace alma::planner {

/// One logged plant sample.
struct PlanSample {
  double t = 0;
  Eigen::VectorXd x, u;
  std::vector<ContactImplicitProblem::PairDiagnostics> pairs;
  Eigen::Vector3d ee_position = Eigen::Vector3d::Zero();
};

struct CriterionResult {
  std::string name;
  double value = 0, threshold = 0;
  bool pass = false;
  bool at_least = false;
};

struct ObjectResult {
  std::string id;
  Eigen::VectorXd final_position, target;
  double estimate_error_max_rel = 0.0;  ///< planner model: the estimate is the model itself
};

struct PlanRunResult {
  std::string scenario;
  std::vector<std::string> state_names, input_names, pair_names, object_ids;
  std::vector<PlanSample> samples;  ///< logged every `log_every` plant steps
  std::vector<CriterionResult> criteria;
  std::vector<ObjectResult> objects;
  std::vector<double> solve_ms;
  int mpc_updates = 0, mpc_failures = 0;
  double diverged_at = -1.0;  ///< time at which the plant integration became non-finite (-1: never)
  bool success = false;
};

/// ALMA C-style standing pose for a model whose joints follow the {LF,RF,LH,RH}_{HAA,HFE,KFE} + ARM_* naming
/// (legs bent, arm folded forward); zero for other joints.
Eigen::VectorXd DefaultStandingPose(const model::Model& model);

/// Fills what a scenario may leave open: the nominal joints (DefaultStandingPose) and, when base_position.z <= 0,
/// the standing base height that puts the feet on the ground (also used as the base target height).
PlannerConfig ResolveRobotDefaults(const model::Model& model, PlannerConfig config);

/// Runs the scenario in the planner's own model. Throws ScenarioError/std::invalid_argument on bad config.
PlanRunResult RunPlan(const Scenario& scenario, bool verbose = false);

class Mpc;
/// One line about the last MPC update at time t from state x (alma plan --verbose, the planner component's
/// `verbose`): solve time, status, cost, merit, constraint violations, base height, the first pair's gap/force at
/// plan nodes 0-2 and the accepted step.
/// The MPC settings of a scenario's run settings (`alma plan` and the planner component share them).
MpcSettings MpcSettingsFrom(const RunSettings& run, int threads);

std::string DescribeUpdate(const Mpc& mpc, const ContactImplicitProblem& problem, double t, const Eigen::VectorXd& x);

/// Writes trajectories.csv, contacts.csv, metrics.json and PNG plots (python3-matplotlib) to `dir`.
/// Returns false (with a message on stderr) if plotting was not possible; CSV and JSON are always written.
bool WritePlanOutputs(const PlanRunResult& result, const std::string& dir);

/// The metrics.json text (shape shared with `alma scenario run`).
std::string MetricsJson(const PlanRunResult& result);

}  // namespace alma::planner
