#include "alma/planner/plan_runner.hpp"

#include "alma/model/algorithms.hpp"
#include "alma/model/model.hpp"

#include <sstream>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include "alma/paths/data_dir.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <stdexcept>

#ifndef ALMA_PLOT_SCRIPT
#define ALMA_PLOT_SCRIPT ""
#endif

namespace alma::planner {
namespace fs = std::filesystem;
using Eigen::VectorXd;

Eigen::VectorXd DefaultStandingPose(const model::Model& model) {
  VectorXd q = VectorXd::Zero(model.nj());
  for (int i = 0; i < model.nj(); ++i) {
    const std::string& n = model.joint_names()[i];
    const bool front = n.rfind("LF_", 0) == 0 || n.rfind("RF_", 0) == 0;
    const bool hind = n.rfind("LH_", 0) == 0 || n.rfind("RH_", 0) == 0;
    auto ends = [&](const char* s) { return n.size() >= 3 && n.compare(n.size() - 3, 3, s) == 0; };
    if ((front || hind) && ends("HFE")) q[i] = front ? 0.6 : -0.6;
    if ((front || hind) && ends("KFE")) q[i] = front ? -1.2 : 1.2;
    if (n == "ARM_SH_FLE") q[i] = 0.0;   // upper arm up
    if (n == "ARM_EL_FLE") q[i] = 2.0;   // forearm forward, slightly down
    if (n == "ARM_WR_FLE") q[i] = 0.6;   // end-effector about 0.65 m ahead of the base, 0.9 m high
  }
  return q.cwiseMax(model.lower_position_limit()).cwiseMin(model.upper_position_limit());
}

namespace {

/// Base height that puts the lowest foot frame at `foot_radius` above the ground for the given pose.
double StandingHeight(const model::Model& model, const PlannerConfig& c, double foot_radius) {
  model::Data<double> data(model);
  VectorXd q = model.Neutral();
  q.segment(7, model.nj()) = c.nominal_joints;
  model::ForwardKinematics(model, data, q);
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& foot : c.foot_frames) lowest = std::min(lowest, data.frame_position[model.FrameIndex(foot)].z());
  return foot_radius - lowest;
}

double Rk4Step(const ContactImplicitProblem& p, double t, double h, VectorXd& x, const VectorXd& u) {
  VectorXd k1, k2, k3, k4;
  bool ok = p.Flow(t, x, u, k1);
  ok = ok && p.Flow(t + h / 2, x + h / 2 * k1, u, k2);
  ok = ok && p.Flow(t + h / 2, x + h / 2 * k2, u, k3);
  ok = ok && p.Flow(t + h, x + h * k3, u, k4);
  if (!ok) return std::numeric_limits<double>::quiet_NaN();
  x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  p.SetPreviousArmVelocities(u, x);  // the plant's arm moved at u's velocities: x's v_a,prev exactly, not filtered
  return 0.0;
}

std::vector<std::string> StateNames(const ContactImplicitProblem& p) {
  std::vector<std::string> n = {"h_lin_x", "h_lin_y", "h_lin_z", "h_ang_x", "h_ang_y", "h_ang_z",
                                "base_x",  "base_y",  "base_z",  "base_yaw", "base_pitch", "base_roll"};
  for (const auto& j : p.robot().joint_names()) n.push_back("q_" + j);
  for (int j = 0; j < p.layout().NumObjects(); ++j) {
    const auto& id = p.config().objects[j].id;
    for (int i = 0; i < p.layout().ObjectDofs(j); ++i) n.push_back(id + "_q" + std::to_string(i));
    for (int i = 0; i < p.layout().ObjectDofs(j); ++i) n.push_back(id + "_v" + std::to_string(i));
  }
  for (int s = 0; s < p.layout().NumPreviousArmVelocities(); ++s)
    n.push_back("v_prev_" + p.robot().joint_names()[p.ArmJoints()[s]]);
  return n;
}

std::vector<std::string> InputNames(const ContactImplicitProblem& p, const std::vector<std::string>& pairs) {
  std::vector<std::string> n;
  const char* axes[3] = {"x", "y", "z"};
  for (const auto& foot : p.config().foot_frames)
    for (auto a : axes) n.push_back("fg_" + foot + "_" + a);
  for (const auto& pair : pairs)
    for (auto a : axes) n.push_back("fm_" + pair + "_" + a);
  for (const auto& j : p.robot().joint_names()) n.push_back("v_" + j);
  for (const auto& pair : pairs) {
    n.push_back("p1_" + pair);
    n.push_back("p2_" + pair);
  }
  return n;
}

/// Ballistic landing point of a point mass at state (c, v) on the plane z = radius (g = 9.81).
Eigen::Vector2d BallisticLanding(const Eigen::Vector3d& c, const Eigen::Vector3d& v, double radius) {
  const double g = 9.81, dz = c.z() - radius;
  const double disc = v.z() * v.z() + 2 * g * std::max(dz, 0.0);
  const double t = (v.z() + std::sqrt(disc)) / g;
  return Eigen::Vector2d(c.x() + v.x() * t, c.y() + v.y() * t);
}

double Metric(const Criterion& c, const Scenario& s, const ContactImplicitProblem& p, const PlanRunResult& r) {
  const Layout& l = p.layout();
  int object = -1;
  for (int j = 0; j < l.NumObjects(); ++j)
    if (s.planner.objects[j].id == c.object) object = j;
  auto pair_selected = [&](int k) {
    if (object >= 0 && l.PairObject(k) != object) return false;
    if (!c.contact.empty() && s.planner.manipulation_frames[l.PairPoint(k)] != c.contact) return false;
    return true;
  };
  const PlanSample& last = r.samples.back();
  if (c.metric == "object_final_error") {
    if (object < 0) throw ScenarioError(s.file + ": criterion '" + c.name + "': object_final_error needs an object");
    const VectorXd q = last.x.segment(l.ObjectPosition(object), l.ObjectDofs(object));
    return (q - s.planner.objects[object].target_position).cwiseAbs().maxCoeff();
  }
  double worst = 0.0;
  if (c.metric == "max_penetration" || c.metric == "max_pulling_force" || c.metric == "peak_normal_force" ||
      c.metric == "max_complementarity" || c.metric == "max_force_at_distance") {
    for (const auto& sample : r.samples)
      for (int k = 0; k < l.NumPairs(); ++k) {
        if (!pair_selected(k)) continue;
        const auto& d = sample.pairs[k];
        const bool geometric = p.object(l.PairObject(k)).IsGeometric();
        if (c.metric == "max_penetration" && geometric) worst = std::max(worst, -d.gap);
        if (c.metric == "max_pulling_force" && geometric) worst = std::max(worst, -d.normal_force);
        if (c.metric == "peak_normal_force") worst = std::max(worst, d.normal_force);
        if (c.metric == "max_complementarity") worst = std::max(worst, std::abs(d.gap * d.normal_force));
        // The relaxed complementarity (2.11) lets a force act at a small distance; this is how much, beyond 1 cm.
        if (c.metric == "max_force_at_distance" && d.gap > 0.01) worst = std::max(worst, d.force.norm());
      }
    return worst;
  }
  if (c.metric == "force_weighted_gap") {
    // Mean gap while force acts, weighted by the normal force (m): 0 for pushes in contact only (2.11).
    double weighted = 0.0, total = 0.0;
    for (const auto& sample : r.samples)
      for (int k = 0; k < l.NumPairs(); ++k) {
        if (!pair_selected(k)) continue;
        const auto& d = sample.pairs[k];
        const double f = std::max(0.0, d.normal_force);
        weighted += f * std::max(0.0, d.gap);
        total += f;
      }
    return total > 0.0 ? weighted / total : 0.0;
  }
  if (c.metric == "landing_error") {
    if (object < 0 || p.object(object).Kind() != ObjectKind::kBall)
      throw ScenarioError(s.file + ": criterion '" + c.name + "': landing_error needs a ball object");
    const double radius = s.planner.objects[object].ball.radius;
    const Eigen::Vector2d target = s.planner.objects[object].target_position.head<2>();
    const int iq = l.ObjectPosition(object), iv = l.ObjectVelocity(object);
    for (size_t i = 1; i < r.samples.size(); ++i) {
      const double z0 = r.samples[i - 1].x[iq + 2], z1 = r.samples[i].x[iq + 2];
      if (z0 > radius && z1 <= radius) {
        const double a = (z0 - radius) / (z0 - z1);
        const Eigen::Vector2d hit = (1 - a) * r.samples[i - 1].x.segment<2>(iq) + a * r.samples[i].x.segment<2>(iq);
        return (hit - target).norm();
      }
    }
    const Eigen::Vector3d c3 = last.x.segment<3>(iq), v3 = last.x.segment<3>(iv);
    return (BallisticLanding(c3, v3, radius) - target).norm();
  }
  if (c.metric == "release_time") {
    if (object < 0) throw ScenarioError(s.file + ": criterion '" + c.name + "': release_time needs an object");
    double release = 0.0;
    for (const auto& sample : r.samples)
      for (int k = 0; k < l.NumPairs(); ++k)
        if (l.PairObject(k) == object && sample.pairs[k].normal_force > 1.0) release = sample.t;
    return release;
  }
  if (c.metric == "final_base_error") {
    return (last.x.segment<2>(Layout::kBasePosition) - s.planner.base_target_position.head<2>()).norm();
  }
  throw ScenarioError(s.file + ": criterion '" + c.name + "': unknown metric '" + c.metric +
                      "' (known: object_final_error, max_penetration, max_pulling_force, peak_normal_force, "
                      "max_complementarity, max_force_at_distance, force_weighted_gap, landing_error, release_time, "
                      "final_base_error)");
}

}  // namespace

PlannerConfig ResolveRobotDefaults(const model::Model& model, PlannerConfig config) {
  if (config.nominal_joints.size() == 0) config.nominal_joints = DefaultStandingPose(model);
  if (config.nominal_joints.size() != model.nj())  // checked here too: the standing height below indexes by it
    throw std::invalid_argument("planner: nominal_joints has " + std::to_string(config.nominal_joints.size()) +
                                " entries, the robot has " + std::to_string(model.nj()) + " joints");
  if (config.base_position.z() <= 0.0) {
    config.base_position.z() = StandingHeight(model, config, 0.03);
    config.base_target_position.z() = config.base_position.z();
  }
  return config;
}

MpcSettings MpcSettingsFrom(const RunSettings& run, int threads) {
  MpcSettings ms;
  ms.iterations_per_update = run.iterations_per_update;
  ms.initial_iterations = run.initial_iterations;
  ms.restart_after_failed_line_searches = run.restart_after_failed_line_searches;
  ms.restart_iterations = run.restart_iterations;
  ms.threads = threads;
  return ms;
}

std::string DescribeUpdate(const Mpc& mpc, const ContactImplicitProblem& problem, double t, const VectorXd& x) {
  std::ostringstream s;
  const auto& r = mpc.LastResult();
  s << "t " << t << " solve " << (mpc.statistics().solve_ms.empty() ? 0.0 : mpc.statistics().solve_ms.back())
    << " ms, status " << ocp::ToString(mpc.statistics().last_status) << ", cost " << r.cost << ", merit " << r.merit
    << ", |g| " << r.max_equality_violation << ", h- " << r.max_inequality_violation << ", dep "
    << r.dependent_equalities << ", z " << x[Layout::kBasePosition + 2];
  const Plan& p = mpc.plan();
  if (problem.layout().NumPairs() > 0 && p.valid && p.x.size() > 2 && p.u.size() > 2) {
    std::vector<ContactImplicitProblem::PairDiagnostics> d0, d1, d2;
    problem.Diagnose(p.x[0], p.u[0], d0);
    problem.Diagnose(p.x[1], p.u[1], d1);
    problem.Diagnose(p.x[2], p.u[2], d2);
    s << ", first pair gap/force at plan nodes 0 " << d0[0].gap << "/" << d0[0].normal_force << ", 1 " << d1[0].gap
      << "/" << d1[0].normal_force << ", 2 " << d2[0].gap << "/" << d2[0].normal_force;
  }
  s << ", step " << (r.iteration_timings.empty() ? -1.0 : r.iteration_timings.back().step);
  return s.str();
}

PlanRunResult RunPlan(const Scenario& scenario, bool verbose) {
  auto model = std::make_shared<const model::Model>(
      model::Model::FromUrdfFile(scenario.planner.urdf_path, model::ModelOptions::AlmaC()));
  const PlannerConfig config = ResolveRobotDefaults(*model, scenario.planner);
  const RunSettings& run = scenario.run;
  auto problem = std::make_shared<ContactImplicitProblem>(model, config, run.threads);
  Mpc mpc(problem, MpcSettingsFrom(run, run.threads));

  PlanRunResult result;
  result.scenario = scenario.name;
  const Layout& l = problem->layout();
  for (int k = 0; k < l.NumPairs(); ++k)
    result.pair_names.push_back(config.manipulation_frames[l.PairPoint(k)] + "_" + config.objects[l.PairObject(k)].id);
  for (const auto& o : config.objects) result.object_ids.push_back(o.id);
  result.state_names = StateNames(*problem);
  result.input_names = InputNames(*problem, result.pair_names);

  VectorXd x = problem->InitialState(), u = VectorXd::Zero(l.nu());
  for (int j = 0; j < l.NumObjects(); ++j)  // balls that start in the gripper
    if (!config.objects[j].attached_to.empty())
      x.segment<3>(l.ObjectPosition(j)) = problem->FramePosition(x, config.objects[j].attached_to);
  const double h = run.plant_step, period = 1.0 / run.mpc_rate;
  const int steps = static_cast<int>(std::lround(run.duration / h));
  const int log_every = std::max(1, static_cast<int>(std::lround(0.01 / h)));
  double next_update = 0.0;
  for (int i = 0; i <= steps; ++i) {
    const double t = i * h;
    if (t >= next_update - 1e-9) {
      mpc.Update(t, x);
      next_update += period;
      if (verbose) std::cerr << DescribeUpdate(mpc, *problem, t, x) << "\n";
    }
    if (!mpc.plan().valid) throw std::runtime_error("planner: the first MPC solve failed");
    if (run.feedback) {
      mpc.plan().Input(t, x, u);
    } else {
      const Plan& plan = mpc.plan();
      u = plan.u[std::clamp(static_cast<int>(std::floor((t - plan.t0) / plan.dt + 1e-9)), 0, plan.Nodes() - 1)];
    }
    if (!u.allFinite()) {  // the feedback policy blew up: a failed run, not a crash
      result.diverged_at = t;
      break;
    }
    if (i % log_every == 0 || i == steps) {
      PlanSample sample;
      sample.t = t;
      sample.x = x;
      sample.u = u;
      problem->Diagnose(x, u, sample.pairs);
      sample.ee_position = problem->FramePosition(x, config.end_effector_frame);
      result.samples.push_back(std::move(sample));
    }
    if (i == steps) break;
    VectorXd x_next = x;
    if (std::isnan(Rk4Step(*problem, t, h, x_next, u)) || !x_next.allFinite()) {
      result.diverged_at = t;  // reported as a failed run, with the samples so far
      break;
    }
    x = x_next;
  }
  result.solve_ms = mpc.statistics().solve_ms;
  result.mpc_updates = mpc.statistics().updates;
  result.mpc_failures = mpc.statistics().failures;

  result.success = result.diverged_at < 0.0;
  for (const Criterion& c : scenario.criteria) {
    CriterionResult cr;
    cr.name = c.name;
    cr.threshold = c.threshold;
    cr.at_least = c.at_least;
    cr.value = Metric(c, scenario, *problem, result);
    cr.pass = c.at_least ? cr.value >= c.threshold : cr.value <= c.threshold;
    result.success = result.success && cr.pass;
    result.criteria.push_back(cr);
  }
  for (int j = 0; j < l.NumObjects(); ++j) {
    ObjectResult o;
    o.id = config.objects[j].id;
    o.final_position = result.samples.back().x.segment(l.ObjectPosition(j), l.ObjectDofs(j));
    o.target = config.objects[j].target_position;
    result.objects.push_back(o);
  }
  return result;
}

std::string MetricsJson(const PlanRunResult& r) {
  nlohmann::json j;
  j["scenario"] = r.scenario;
  j["success"] = r.success;
  j["criteria"] = nlohmann::json::array();
  for (const auto& c : r.criteria)
    j["criteria"].push_back({{"name", c.name}, {"value", c.value}, {"threshold", c.threshold}, {"pass", c.pass},
                             {"at_least", c.at_least}});
  j["objects"] = nlohmann::json::array();
  for (const auto& o : r.objects)
    j["objects"].push_back({{"id", o.id},
                            {"final", std::vector<double>(o.final_position.data(), o.final_position.data() + o.final_position.size())},
                            {"target", std::vector<double>(o.target.data(), o.target.data() + o.target.size())},
                            {"estimate_error_max_rel", o.estimate_error_max_rel}});
  std::vector<double> sorted = r.solve_ms;
  std::sort(sorted.begin(), sorted.end());
  j["mpc"] = {{"updates", r.mpc_updates},
              {"failures", r.mpc_failures},
              {"diverged_at", r.diverged_at},
              {"solve_ms_median", sorted.empty() ? 0.0 : sorted[sorted.size() / 2]},
              {"solve_ms_max", sorted.empty() ? 0.0 : sorted.back()}};
  j["model"] = "planner";  // the planner's own model (no Bullet)
  return j.dump(2);
}

bool WritePlanOutputs(const PlanRunResult& r, const std::string& dir) {
  fs::create_directories(dir);
  {
    std::ofstream f(fs::path(dir) / "trajectories.csv");
    if (!f) throw std::runtime_error("cannot write '" + (fs::path(dir) / "trajectories.csv").string() + "'");
    f << "t";
    for (const auto& n : r.state_names) f << "," << n;
    for (const auto& n : r.input_names) f << "," << n;
    f << ",ee_x,ee_y,ee_z\n";
    for (const auto& s : r.samples) {
      f << s.t;
      for (int i = 0; i < s.x.size(); ++i) f << "," << s.x[i];
      for (int i = 0; i < s.u.size(); ++i) f << "," << s.u[i];
      f << "," << s.ee_position.x() << "," << s.ee_position.y() << "," << s.ee_position.z() << "\n";
    }
  }
  {
    std::ofstream f(fs::path(dir) / "contacts.csv");
    f << "t";
    for (const auto& n : r.pair_names)
      f << "," << n << "_gap," << n << "_gap_rate," << n << "_normal_force," << n << "_slack1," << n << "_slack2";
    f << "\n";
    for (const auto& s : r.samples) {
      f << s.t;
      for (const auto& d : s.pairs)
        f << "," << d.gap << "," << d.gap_rate << "," << d.normal_force << "," << d.slack1 << "," << d.slack2;
      f << "\n";
    }
  }
  std::ofstream(fs::path(dir) / "metrics.json") << MetricsJson(r) << "\n";
  std::string script = ALMA_PLOT_SCRIPT;
  if (!fs::exists(script)) script = (fs::path(alma::paths::DataDir()) / "scripts" / "plot_plan.py").string();
  if (!fs::exists(script)) {
    std::cerr << "alma plan: plot script not found; CSV and metrics.json written, no PNG\n";
    return false;
  }
  std::string objects;
  for (const auto& id : r.object_ids) objects += (objects.empty() ? "" : ",") + id;
  // Debian's interpreter has python3-matplotlib; a python3 earlier on PATH (pyenv, venv) may not.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string cmd = python + " '" + script + "' '" + dir + "' '" + objects + "'";
  if (std::system(cmd.c_str()) != 0) {
    std::cerr << "alma plan: plotting failed (is python3-matplotlib installed?); CSV and metrics.json written\n";
    return false;
  }
  return true;
}

}  // namespace alma::planner
