#pragma once
/// The full stack for a scenario file (docs/scenarios.md): the Bullet world and the launch file that run the
/// scenario's experiment on sim + joint driver | estimator + planner + WBC, generated from the scenario so that the
/// simulator's robot pose and objects are exactly the planner's. Pure YAML generation: no DDS here.
///
/// Scenario keys read here (besides robot, objects, planner of the planner's own run): `run.sim`, e.g.
///   run:
///     duration: 6.0
///     sim:
///       mode: lockstep            # lockstep (deterministic, default) | realtime
///       backend: sim              # joint driver: sim (DDS to the simulator) | can (user-space CAN buses to the
///                                 # actuator emulator in hardware-in-the-loop mode, docs/can-protocol.md)
///       estimator: open_loop      # open_loop (thesis 3.5) | ground_truth (A/B)
///       wbc: {rate_hz: 500, mode: hierarchical, use_feedback: false}
///       door_coulomb: 0.0         # Coulomb friction of the simulated doors [N m] (the planner has none)
///       door_friction: 0.8        # surface friction of the simulated door panels (the planner's contact has none)
///       params: {wbc: {joint_kp: [...]}, estimator: {...}}   # further component parameters (their schemas)
///       criteria: [...]           # full-stack criteria (same form as `criteria`); default: derived from them
#include "alma/model/model.hpp"
#include "alma/planner/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace alma::scenario {

/// `run.sim` of a scenario, validated.
struct StackSettings {
  bool lockstep = true;
  bool can_backend = false;  ///< joint driver over CAN through the actuator emulator (hil)
  bool ground_truth_estimator = false;
  double wbc_rate_hz = 500.0;
  std::string wbc_mode = "hierarchical";
  bool wbc_feedback = false;
  double door_coulomb = 0.0;
  /// Surface friction of the simulated door panels (times the robot's 1.0, Bullet's rule); the planner's contact
  /// is frictionless (2.12).
  double door_friction = 0.8;
  int solver_iterations = 20;  ///< Bullet's constraint-solver iterations per step (world.solver_iterations)
  std::vector<planner::Criterion> criteria;  ///< full-stack success criteria
  /// `run.sim.set`: scenario overrides (key=value, as --set) for the full-stack run only, applied before the
  /// command line's; `alma plan` ignores them.
  std::vector<std::string> set;
  /// Further parameters per component (sim, joint_driver, estimator, planner, wbc), merged over the generated
  /// ones and validated by the component's schema when the launch file is loaded.
  YAML::Node params;
};

/// Reads `run.sim` (throws planner::ScenarioError naming the file and key). Without `run.sim.criteria` the
/// planner criteria are used with the stack's looser thresholds where the thesis reports them (door angle 0.1 rad).
StackSettings ReadStackSettings(const planner::Scenario& scenario);

/// The scenario as the full stack runs it: loaded with `run.sim.set` and then `overrides` (the command line's
/// --set, which win). `all_overrides` receives both lists in that order (what the planner component is given).
planner::Scenario LoadFullStackScenario(const std::string& name_or_file, const std::vector<std::string>& overrides,
                                        std::vector<std::string>* all_overrides);

/// The robot configuration of the scenario after the planner's defaults (standing pose, standing height).
planner::PlannerConfig ResolvedConfig(const planner::Scenario& scenario, const model::Model& model);

/// World file (docs/sim.md): ground, the robot at the scenario's base pose and nominal joints, one simulated object
/// per scenario object. Doors: the simulator turns doors about +z, the planner about -z (R_IO = Rz(yaw - theta)),
/// so a planner door (hinge, yaw, theta) is the simulated door (hinge, yaw, -theta) with a mirrored range.
YAML::Node MakeWorld(const planner::Scenario& scenario, const planner::PlannerConfig& config,
                     const StackSettings& settings);

/// Launch file (docs/runtime.md): process `sim` (sim, joint_driver) and process `control` (estimator, planner,
/// wbc on `clock: sim`, answering the lockstep simulator). The planner reads the same scenario file with the same
/// overrides; the WBC's plan layout (manipulation frames, object DoFs) follows the scenario.
YAML::Node MakeLaunch(const planner::Scenario& scenario, const std::vector<std::string>& overrides,
                      const std::string& world_file, const StackSettings& settings);

/// Planner convention of a simulated object's coordinates (doors: theta_planner = -theta_sim).
double PlannerCoordinate(planner::ObjectKind kind, int dof, double sim_value);

/// The metrics `alma scenario run` measures (docs/scenarios.md, "Metrics"); a full-stack criterion with another
/// metric is an error of the scenario file.
const std::vector<std::string>& FullStackMetrics();
/// Contact frames the simulator reports forces for, in the slot order of RobotState.contact (docs/messages.md).
const std::vector<std::string>& ContactSlots();

}  // namespace alma::scenario
