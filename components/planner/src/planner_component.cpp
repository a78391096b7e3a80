#include "alma/planner/planner_component.hpp"

#include "alma/model/model.hpp"
#include "alma/planner/euler.hpp"
#include "alma/planner/plan_runner.hpp"
#include "alma/runtime/param_paths.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace alma::planner {

void PlannerComponent::DeclareParams(runtime::ParamSchema& s) {
  s.String("scenario").Required().Doc("scenario name (config/scenarios) or YAML file: robot, objects, planner settings");
  s.StringList("set").Default(std::vector<std::string>{}).Doc("scenario overrides key=value");
  s.Int("threads").Default(1).Range(1, 16).Doc("solver threads");
  s.Bool("verbose").Default(false).Doc("print every MPC update (as alma plan --verbose) on stderr");
  s.String("robot_state_topic").Default(std::string("/alma/robot_state"));
  s.String("object_state_topic").Default(std::string("/alma/object_state"));
  s.String("task_reference_topic").Default(std::string("/alma/task_reference"));
  s.String("gait_command_topic").Default(std::string("/alma/gait_command"));
  s.String("plan_topic").Default(std::string("/alma/mpc_plan"));
  s.String("grasp_command_topic").Default(std::string("/alma/grasp_command"))
      .Doc("release commands (Grasp) of the balls held at start (attached_to)");
  s.Double("release_force_threshold").Default(1.0).Range(0.0, 1e3)
      .Doc("[N] a held object is released once no planned force on it exceeds this at any node");
  s.Bool("use_sim_time").Default(false).Doc("take time from the simulator's SimClock");
  s.String("clock_topic").Default(std::string("/alma/sim/clock"));
}

void PlannerComponent::OnConfigure(const runtime::Params& p) {
  scenario_ = LoadScenario(runtime::ResolveParamPath(p.Get<std::string>("scenario"), p),
                           p.Get<std::vector<std::string>>("set"));
  auto model = std::make_shared<const model::Model>(
      model::Model::FromUrdfFile(scenario_.planner.urdf_path, model::ModelOptions::AlmaC()));
  const PlannerConfig config = ResolveRobotDefaults(*model, scenario_.planner);
  verbose_ = p.Get<bool>("verbose");
  const int threads = static_cast<int>(p.Get<int64_t>("threads"));
  problem_ = std::make_shared<ContactImplicitProblem>(model, config, threads);
  if (problem_->layout().nx() > static_cast<int>(msg::MAX_PLAN_NX) ||
      problem_->layout().nu() > static_cast<int>(msg::MAX_PLAN_NU) ||
      problem_->Dimensions().nodes + 1 > static_cast<int>(msg::MAX_PLAN_NODES))
    throw std::invalid_argument("planner: the problem is larger than MpcPlan can carry (nx <= 64, nu <= 96, nodes < 200)");
  mpc_ = std::make_unique<Mpc>(problem_, MpcSettingsFrom(scenario_.run, threads));
  for (const auto& o : config.objects) {
    object_q_.push_back(o.initial_position);
    object_v_.push_back(o.initial_velocity);
  }
  auto& part = participant();
  robot_state_ = std::make_unique<runtime::Subscription<msg::RobotState>>(part, p.Get<std::string>("robot_state_topic"),
                                                                          runtime::QosProfile::kState);
  object_state_ = std::make_unique<runtime::Subscription<msg::ObjectState>>(
      part, p.Get<std::string>("object_state_topic"), runtime::QosProfile::kState);
  task_reference_ = std::make_unique<runtime::Subscription<msg::TaskReference>>(
      part, p.Get<std::string>("task_reference_topic"), runtime::QosProfile::kPlan);
  gait_command_ = std::make_unique<runtime::Subscription<msg::GaitCommand>>(
      part, p.Get<std::string>("gait_command_topic"), runtime::QosProfile::kPlan);
  plan_pub_ = std::make_unique<runtime::Publisher<msg::MpcPlan>>(part, p.Get<std::string>("plan_topic"),
                                                                  runtime::QosProfile::kPlan);
  grasp_pub_ = std::make_unique<runtime::Publisher<msg::Grasp>>(part, p.Get<std::string>("grasp_command_topic"),
                                                                 runtime::QosProfile::kStatus);
  release_force_ = p.Get<double>("release_force_threshold");
  release_sent_.assign(config.objects.size(), 0);
  object_seen_.assign(config.objects.size(), 0);
  grasp_seq_ = 0;
  if (p.Get<bool>("use_sim_time"))
    sim_clock_ = std::make_unique<runtime::Subscription<msg::SimClock>>(part, p.Get<std::string>("clock_topic"),
                                                                        runtime::QosProfile::kStatus);
  SetRate(scenario_.run.mpc_rate);
}

void PlannerComponent::OnCleanup() {
  plan_pub_.reset();
  grasp_pub_.reset();
  sim_clock_.reset();
  gait_command_.reset();
  task_reference_.reset();
  object_state_.reset();
  robot_state_.reset();
  mpc_.reset();
  problem_.reset();
  object_q_.clear();
  object_v_.clear();
  started_ = false;
}

namespace {
constexpr int kSolveFaultCodeBase = 800;
}  // namespace

runtime::StepStatus PlannerComponent::Step(const runtime::StepContext& step_in) {
  runtime::StepContext step = step_in;
  if (sim_clock_) {  // simulation time: wait for the first tick
    if (!sim_clock_->Latest(clock_)) return runtime::StepStatus::Ok();
    step.now_ns = clock_.sim_time_ns();
  }
  if (!robot_state_->Latest(robot_) || !robot_.valid()) return runtime::StepStatus::Ok();  // waiting for the estimator
  if (!started_) {  // plan time t = 0 at the first step with a state (simulation time may start at 0)
    started_ = true;
    start_ns_ = step.now_ns;
  }
  const Layout& l = problem_->layout();
  // Objects: by index in the scenario (object id = index); unknown entries keep the last known state.
  if (object_state_->Latest(objects_msg_)) {
    for (uint32_t e = 0; e < std::min<uint32_t>(objects_msg_.count(), msg::MAX_OBJECTS); ++e) {
      const auto& entry = objects_msg_.objects()[e];
      const uint32_t j = entry.id();
      if (j >= object_q_.size() || static_cast<int>(entry.nq()) != l.ObjectDofs(j)) continue;
      for (int i = 0; i < l.ObjectDofs(j); ++i) {
        object_q_[j][i] = entry.q()[i];
        object_v_[j][i] = entry.v()[i];
      }
      object_seen_[j] = 1;
    }
  }
  if (task_reference_->Latest(task_) && task_.header().seq() != last_task_seq_) {
    last_task_seq_ = task_.header().seq();
    TaskTargets targets = problem_->targets();
    for (int i = 0; i < 3; ++i) targets.alpha[i] = task_.alpha()[i];
    targets.ee_position = Eigen::Vector3d(task_.ee_position()[0], task_.ee_position()[1], task_.ee_position()[2]);
    const auto& qo = task_.ee_orientation();
    targets.ee_rotation = Eigen::Quaterniond(qo[3], qo[0], qo[1], qo[2]).normalized().toRotationMatrix();
    const Eigen::Vector3d new_base(task_.base_position()[0], task_.base_position()[1], task_.base_position()[2]);
    if (new_base != targets.base_position) {  // a moving base reference restarts from where it is now
      const double now = (step.now_ns - start_ns_) * 1e-9;
      targets.base_start = targets.BaseReference(now);
      targets.base_start_time = now;
      targets.base_position = new_base;
    }
    for (uint32_t k = 0; k < std::min<uint32_t>(task_.object_count(), msg::MAX_OBJECT_TARGETS); ++k) {
      const auto& t = task_.objects()[k];
      if (t.object_id() >= targets.object_position.size()) continue;
      const int j = static_cast<int>(t.object_id());
      Eigen::VectorXd target = targets.object_position[j];
      for (int i = 0; i < target.size() && i < static_cast<int>(t.nq()); ++i) target[i] = t.q()[i];
      if (target != targets.object_position[j]) {  // a ramped reference restarts from where it is now
        const double now = (step.now_ns - start_ns_) * 1e-9;
        for (int i = 0; i < target.size(); ++i) targets.object_start[j][i] = targets.ObjectReference(j, i, now);
        targets.object_start_time[j] = now;
        targets.object_position[j] = target;
      }
    }
    problem_->SetTargets(targets);
  }
  if (gait_command_->Latest(gait_) && gait_.header().seq() != last_gait_seq_) {
    last_gait_seq_ = gait_.header().seq();
    const auto& g = gait_.gait();
    Gait gait = g.type() == msg::GAIT_TROT ? Gait::Trot(0.5 * g.period() > 0 ? 0.5 * g.period() : 0.35)
                : g.type() == msg::GAIT_PAW_UP ? Gait::PawUp(std::min<int>(g.paw_leg(), 3))
                                               : Gait::Stance();
    gait.SetStartTime((step.now_ns - start_ns_) * 1e-9);
    problem_->SetGait(gait);
  }
  const auto& r = robot_;
  Eigen::VectorXd qj(l.NumJoints()), qdj(l.NumJoints());
  for (int i = 0; i < l.NumJoints(); ++i) {
    qj[i] = r.q()[i];
    qdj[i] = r.qd()[i];
  }
  const Eigen::Vector3d pos(r.base_position()[0], r.base_position()[1], r.base_position()[2]);
  const Eigen::Quaterniond quat(r.base_orientation()[3], r.base_orientation()[0], r.base_orientation()[1],
                                r.base_orientation()[2]);
  const Eigen::Vector3d v(r.base_linear_velocity()[0], r.base_linear_velocity()[1], r.base_linear_velocity()[2]);
  const Eigen::Vector3d w(r.base_angular_velocity()[0], r.base_angular_velocity()[1], r.base_angular_velocity()[2]);
  Eigen::VectorXd x = problem_->StateFromMeasurement(pos, quat, v, w, qj, qdj, object_q_, object_v_);
  // A ball held at start whose state has not arrived yet is where its frame is (as alma plan starts it), not at
  // the file's initial position (which would read as a ball far from the hand, i.e. thrown).
  for (size_t j = 0; j < object_seen_.size(); ++j)
    if (!object_seen_[j] && !problem_->config().objects[j].attached_to.empty())
      x.segment<3>(l.ObjectPosition(static_cast<int>(j))) =
          problem_->FramePosition(x, problem_->config().objects[j].attached_to);
  const double t = (step.now_ns - start_ns_) * 1e-9;
  const bool ok = mpc_->Update(t, x);
  if (verbose_) std::fprintf(stderr, "[planner] %s%s\n", DescribeUpdate(*mpc_, *problem_, t, x).c_str(), ok ? "" : " (rejected)");
  // A failed update keeps the last good plan (published below) and shows on ComponentStatus:
  // error_code 800 + the solver status, last_error the status name; the next good update clears it.
  if (ok) {
    ReportFault(0, nullptr);
  } else {
    const ocp::SolveStatus st = mpc_->LastResult().status;
    const bool solver_failed = st == ocp::SolveStatus::kNumericalFailure || st == ocp::SolveStatus::kInvalidInput ||
                               st == ocp::SolveStatus::kLineSearchFailed;
    ReportFault(kSolveFaultCodeBase + static_cast<int>(st),
                solver_failed ? ocp::ToString(st) : "MPC update rejected (cost jump or non-finite plan)");
  }
  if (!mpc_->plan().valid) return runtime::StepStatus::Ok();  // nothing good to publish yet
  FillPlan(start_ns_ + static_cast<uint64_t>(mpc_->plan().t0 * 1e9), step.cycle, ok);
  if (!plan_pub_->Publish(plan_)) return runtime::StepStatus::Error(1, "MpcPlan publish refused");
  // Grasp release (docs/scenarios.md, "Ball throw"): a ball held at start is let go once an accepted plan puts no
  // force on it at any node; the command is repeated at every update from then on (the receiver ignores repeats).
  const auto& objects = problem_->config().objects;
  for (size_t j = 0; j < objects.size(); ++j) {
    if (objects[j].attached_to.empty()) continue;
    if (!release_sent_[j] && ok && PlanReleasesObject(mpc_->plan(), l, static_cast<int>(j), release_force_)) {
      release_sent_[j] = 1;
      std::fprintf(stderr, "[%s] release of '%s' at t = %.3f s (no planned force on it in the horizon)\n",
                   Name().c_str(), objects[j].id.c_str(), t);
    }
    if (!release_sent_[j]) continue;
    runtime::FillHeader(grasp_.header(), step.now_ns, grasp_seq_++, "world");
    grasp_.object_id(static_cast<uint32_t>(j));
    grasp_.name().fill('\0');
    std::strncpy(grasp_.name().data(), objects[j].id.c_str(), grasp_.name().size() - 1);
    grasp_.frame().fill('\0');
    std::strncpy(grasp_.frame().data(), objects[j].attached_to.c_str(), grasp_.frame().size() - 1);
    grasp_.state(msg::GRASP_RELEASED);
    if (!grasp_pub_->Publish(grasp_)) return runtime::StepStatus::Error(2, "Grasp publish refused");
  }
  return runtime::StepStatus::Ok();
}

void PlannerComponent::FillPlan(uint64_t t0_ns, uint64_t seq, bool ok) {
  const Plan& p = mpc_->plan();
  const Layout& l = problem_->layout();
  const int N = p.Nodes(), nx = l.nx(), nu = l.nu();
  runtime::FillHeader(plan_.header(), t0_ns, seq, "world");
  plan_.t0_ns(t0_ns);
  plan_.dt(p.dt);
  plan_.nodes(N + 1);
  plan_.nx(nx);
  plan_.nu(nu);
  plan_.x().resize(static_cast<size_t>(N + 1) * nx);
  plan_.u().resize(static_cast<size_t>(N + 1) * nu);
  plan_.foot_contact().resize(N + 1);
  plan_.manip_contact().resize(N + 1);
  for (int k = 0; k <= N; ++k) {
    Eigen::Map<Eigen::VectorXd>(plan_.x().data() + static_cast<size_t>(k) * nx, nx) = p.x[k];
    const Eigen::VectorXd& uk = p.u[std::min(k, N - 1)];  // last input repeated at node N
    Eigen::Map<Eigen::VectorXd>(plan_.u().data() + static_cast<size_t>(k) * nu, nu) = uk;
    uint8_t feet = 0, manip = 0;
    for (int i = 0; i < kNumFeet; ++i)
      if (p.modes[k].stance[i]) feet |= static_cast<uint8_t>(1u << i);
    for (int pair = 0; pair < l.NumPairs() && pair < 8; ++pair)
      if (uk.segment<3>(l.ManipulationForce(pair)).norm() > 1.0) manip |= static_cast<uint8_t>(1u << pair);
    plan_.foot_contact()[k] = feet;
    plan_.manip_contact()[k] = manip;
  }
  const int gain_nodes = std::min<int>(N, msg::MAX_GAIN_NODES);
  plan_.has_gains(!p.K.empty());
  plan_.gain_nodes(plan_.has_gains() ? gain_nodes : 0);
  plan_.gains().resize(plan_.has_gains() ? static_cast<size_t>(gain_nodes) * nu * nx : 0);
  for (int k = 0; k < static_cast<int>(plan_.gain_nodes()); ++k)  // row-major nu x nx per node
    for (int a = 0; a < nu; ++a)
      for (int b = 0; b < nx; ++b) plan_.gains()[(static_cast<size_t>(k) * nu + a) * nx + b] = p.K[k](a, b);
  const auto& result = mpc_->LastResult();
  plan_.solver_status(ok ? static_cast<int32_t>(result.status) : -static_cast<int32_t>(result.status) - 1);
  plan_.iterations(result.iterations);
  plan_.cost(result.cost);
  plan_.solve_time_ms(mpc_->statistics().solve_ms.empty() ? 0.0 : mpc_->statistics().solve_ms.back());
}

}  // namespace alma::planner
