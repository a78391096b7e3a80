// The contact-implicit OCP (2.1): dynamics (2.5)-(2.8), (2.18), constraints (2.9)-(2.11), cost (2.4),
// with exact first derivatives (robot kinematics from the model library, objects by small AD, the rest by hand).
#include "alma/planner/contact_implicit_problem.hpp"

#include "alma/model/algorithms.hpp"
#include "alma/model/centroidal_kinematics.hpp"
#include "alma/model/static_torques.hpp"
#include "alma/model/model.hpp"
#include "alma/ocp_solver/penalty.hpp"
#include "alma/planner/euler.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace alma::planner {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct ContactImplicitProblem::Workspace {
  Workspace(const model::Model& model, const std::vector<std::string>& frames, const Layout& layout,
            const std::vector<std::unique_ptr<ObjectModel>>& objects, const std::vector<int>& torque_joints_v)
      : kin(model, frames), kd(kin.MakeOutput()), data(model),
        torque(model, torque_joints_v, std::max(1, layout.NumManipulationPoints())) {
    const int nx = layout.nx(), nu = layout.nu(), nv = model.nv(), nf = static_cast<int>(frames.size());
    point_forces.setZero(3, layout.NumManipulationPoints());
    point_model_frames.assign(std::max(1, layout.NumManipulationPoints()), 0);

    q.setZero(model.nq());
    v.setZero(nv);
    dvb_dx.setZero(6, nx);
    dvb_du.setZero(6, nu);
    tmp6.setZero(6, nv);
    frame_velocity.assign(nf, Vector3d::Zero());
    dr_dx.assign(nf, MatrixXd::Zero(3, nx));
    dvf_dx.assign(nf, MatrixXd::Zero(3, nx));
    dvf_du.assign(nf, MatrixXd::Zero(3, nu));
    dcom_dx.setZero(3, nx);
    tmp3x.setZero(3, nx);
    tmp3x2.setZero(3, nx);
    tmpnx.setZero(PairQuantities::kMaxDof, nx);
    res_x.setZero(18, nx);
    res_u.setZero(18, nu);
    res.setZero();
    row_x.setZero(nx);
    row_u.setZero(nu);
    fx.setZero(nx, nx);
    fu.setZero(nx, nu);
    f.setZero(nx);
    zero_joint_velocity.setZero(layout.NumJoints());
    zero_input.setZero(nu);
    pairs.resize(layout.NumPairs());
    gap_rows.assign(layout.NumPairs(), -1);
    for (int k = 0; k < layout.NumPairs(); ++k) ResizeFor(objects[layout.PairObject(k)]->Dofs(), pairs[k]);
    free.resize(objects.size());
    for (size_t j = 0; j < objects.size(); ++j) ResizeFor(objects[j]->Dofs(), free[j]);
  }
  model::CentroidalKinematics kin;
  model::CentroidalKinematicsDerivatives kd;
  model::Data<double> data;  ///< for the values-only momentum matrix of (2.6)
  VectorXd q, v;
  Matrix6d Ab, Ab_inv;
  Eigen::PartialPivLU<Matrix6d> lu;
  Matrix3d T, T_inv;
  MatrixXd dvb_dx, dvb_du, tmp6;
  std::vector<Vector3d> frame_velocity;
  std::vector<MatrixXd> dr_dx, dvf_dx, dvf_du;
  MatrixXd dcom_dx, tmp3x, tmp3x2, tmpnx;
  MatrixXd res_x, res_u;  ///< point-mass contact residual Jacobians (18 x nx, 18 x nu)
  Eigen::Matrix<double, 18, 1> res;
  Eigen::RowVectorXd row_x, row_u;
  MatrixXd fx, fu;
  VectorXd f;
  VectorXd zero_joint_velocity, zero_input;
  std::vector<PairQuantities> pairs;
  std::vector<int> gap_rows;  ///< per pair: its phi >= 0 row in h, or -1
  model::StaticTorques torque;                ///< arm torque rows of (2.10) and their derivatives
  Eigen::Matrix3Xd point_forces;              ///< total manipulation force per contact point (on the robot)
  std::vector<int> point_model_frames;        ///< model frame index per contact point
  std::vector<FreeDynamics> free;
};

namespace {

/// Relative weight of the slack inputs of point-mass pairs (their penalty is the vector residual cost).
constexpr double kPointMassSlackRegularization = 1e-3;
/// No-penetration beyond a door panel's edges: softplus smoothing [m] and relaxation slope (phi + k o >= 0).
constexpr double kPanelEdgeSmoothing = 0.01, kPanelEdgeRelaxation = 10.0;

/// Maps a derivative w.r.t. the model's tangent coordinates dq (nv) to the planner's state x:
/// dq = [d r_IB, T(e) d e, d q_j]. Writes the q_b and q_j columns of `out` (other columns untouched).
template <typename In, typename Out>
void TangentToState(const In& dq, const Matrix3d& T, int na, Out&& out) {
  out.middleCols(Layout::kBasePosition, 3) = dq.leftCols(3);
  out.middleCols(Layout::kBaseEuler, 3).noalias() = dq.middleCols(3, 3) * T;
  out.middleCols(Layout::kJoints, na) = dq.rightCols(na);
}

}  // namespace

ContactImplicitProblem::ContactImplicitProblem(std::shared_ptr<const model::Model> model, PlannerConfig config,
                                               int workers)
    : model_(std::move(model)), config_(std::move(config)) {
  if (!model_) throw std::invalid_argument("planner: no robot model");
  if (!model_->floating_base()) throw std::invalid_argument("planner: the robot model must have a floating base");
  const int na = model_->nj();
  if (config_.foot_frames.size() != kNumFeet)
    throw std::invalid_argument("planner: foot_frames must name exactly 4 feet (LF, RF, LH, RH order)");
  if (!(config_.dt > 0.0) || !(config_.horizon >= config_.dt))
    throw std::invalid_argument("planner: horizon and dt must be positive with horizon >= dt");
  nodes_ = config_.Nodes();
  if (config_.manipulation_frames.empty() && !config_.objects.empty())
    throw std::invalid_argument("planner: objects given but no manipulation contact points");

  // Frames: feet, manipulation points (may coincide with feet: virtual contact points, 2.3.1), end-effector.
  auto frame_slot = [this](const std::string& name, const char* what) {
    if (!model_->HasFrame(name))
      throw std::invalid_argument(std::string("planner: ") + what + " frame '" + name + "' does not exist in " +
                                  model_->source());
    auto it = std::find(frames_.begin(), frames_.end(), name);
    if (it != frames_.end()) return static_cast<int>(it - frames_.begin());
    frames_.push_back(name);
    return static_cast<int>(frames_.size()) - 1;
  };
  for (const auto& name : config_.foot_frames) foot_frame_.push_back(frame_slot(name, "foot contact"));
  for (const auto& name : config_.manipulation_frames)
    manipulation_frame_.push_back(frame_slot(name, "manipulation contact"));
  ee_frame_ = frame_slot(config_.end_effector_frame, "end-effector");

  if (!config_.manipulation_radii.empty() && config_.manipulation_radii.size() != config_.manipulation_frames.size())
    throw std::invalid_argument("planner: manipulation_radii must have one entry per manipulation frame");
  std::vector<int> dofs;
  for (const auto& object : config_.objects) {
    const std::string where = "planner: object '" + object.id + "': ";
    const int n = object.Dofs();
    auto check_size = [&](const VectorXd& vec, const char* name) {
      if (vec.size() != n)
        throw std::invalid_argument(where + name + " has " + std::to_string(vec.size()) + " entries, expected " +
                                    std::to_string(n));
    };
    check_size(object.initial_position, "initial_position");
    check_size(object.initial_velocity, "initial_velocity");
    check_size(object.target_position, "target_position");
    check_size(object.target_velocity, "target_velocity");
    switch (object.kind) {
      case ObjectKind::kDoor:
        if (!(object.door.mass > 0)) throw std::invalid_argument(where + "mass must be > 0");
        if (!(object.door.width > 0) || !(object.door.height > 0) || !(object.door.thickness > 0))
          throw std::invalid_argument(where + "width, height and thickness must be > 0");
        if (object.door.stiffness < 0 || object.door.damping < 0)
          throw std::invalid_argument(where + "stiffness and damping must be >= 0");
        objects_.push_back(MakeDoor(object.door));
        break;
      case ObjectKind::kBall:
        if (!(object.ball.mass > 0)) throw std::invalid_argument(where + "mass must be > 0");
        objects_.push_back(MakeBall(object.ball));
        break;
      case ObjectKind::kBox:
        if (!(object.box.mass > 0)) throw std::invalid_argument(where + "mass must be > 0");
        if (object.box.friction < 0) throw std::invalid_argument(where + "friction must be >= 0");
        objects_.push_back(MakeBox(object.box));
        break;
    }
    dofs.push_back(n);
  }
  arm_joints_ = ArmJointIndices(*model_);
  layout_ = Layout(na, kNumFeet, static_cast<int>(config_.manipulation_frames.size()), dofs,
                   PreviousArmVelocityCount(*model_, config_));

  nominal_joints_ = config_.nominal_joints.size() ? config_.nominal_joints : VectorXd::Zero(na);
  if (nominal_joints_.size() != na)
    throw std::invalid_argument("planner: nominal_joints has " + std::to_string(nominal_joints_.size()) +
                                " entries, the robot has " + std::to_string(na) + " joints");
  joint_leg_.assign(na, -1);  // leg joints by the {LF,RF,LH,RH}_ prefix of the foot frames' legs
  static const char* legs[kNumFeet] = {"LF_", "RF_", "LH_", "RH_"};
  for (int i = 0; i < na; ++i)
    for (int leg = 0; leg < kNumFeet; ++leg)
      if (model_->joint_names()[i].rfind(legs[leg], 0) == 0) joint_leg_[i] = leg;
  const double margin = config_.constraints.joint_limit_margin;
  joint_lower_ = model_->lower_position_limit().array() + margin;
  joint_upper_ = model_->upper_position_limit().array() - margin;
  joint_velocity_limit_ = model_->velocity_limit();
  mass_ = model_->total_mass();

  const int npairs = layout_.NumPairs();
  max_equalities_ = 4 * kNumFeet + 7 * npairs;
  max_inequalities_ = kNumFeet + 5 * npairs;
  if (config_.constraints.arm_torque_limits) max_inequalities_ += 2 * static_cast<int>(arm_joints_.size());
  open_at_first_node_.assign(npairs, 0);
  released_.assign(layout_.NumObjects(), 0);

  gait_ = config_.gait_phases.empty() ? Gait::FromName(config_.gait, config_.paw_height)
                                     : Gait(config_.gait, config_.gait_phases, config_.gait_swing_height);
  gait_.SetLeadIn(config_.gait_lead_in);
  if (std::isfinite(config_.gait_switch_time))
    gait_.SwitchAt(config_.gait_switch_time, Gait::FromName(config_.gait_switch_to, config_.paw_height));
  targets_.alpha = config_.weights.alpha;
  targets_.base_position = config_.base_target_position;
  targets_.base_speed = config_.base_target_speed;
  targets_.base_start = config_.base_position;
  targets_.base_start_time = 0.0;
  targets_.base_euler_zyx = config_.base_target_euler_zyx;
  targets_.ee_position = config_.ee_target_position;
  targets_.ee_rotation = RotationZyx<double>(config_.ee_target_euler_zyx);
  for (const auto& object : config_.objects) {
    targets_.object_position.push_back(object.target_position);
    targets_.object_velocity.push_back(object.target_velocity);
    targets_.object_start.push_back(object.initial_position);
    targets_.object_speed.push_back(object.target_speed);
    targets_.object_start_time.push_back(object.target_start_time);
    targets_.object_settle_time.push_back(object.target_settle_time);
  }
  std::vector<int> torque_joints_v;
  if (config_.constraints.arm_torque_limits)
    for (int i : arm_joints_) torque_joints_v.push_back(6 + i);
  for (int w = 0; w < std::max(1, workers) + 1; ++w) {
    workspaces_.push_back(std::make_unique<Workspace>(*model_, frames_, layout_, objects_, torque_joints_v));
    for (int p = 0; p < layout_.NumManipulationPoints(); ++p)
      workspaces_.back()->point_model_frames[p] = workspaces_.back()->kin.frame_indices()[manipulation_frame_[p]];
  }
}

ContactImplicitProblem::~ContactImplicitProblem() = default;

std::vector<int> ArmJointIndices(const model::Model& model) {
  std::vector<int> arm;
  for (int i = 0; i < model.nj(); ++i)
    if (model.joint_names()[i].rfind("ARM_", 0) == 0) arm.push_back(i);
  return arm;
}

int PreviousArmVelocityCount(const model::Model& model, const PlannerConfig& config) {
  return config.weights.arm_joint_acceleration > 0.0 ? static_cast<int>(ArmJointIndices(model).size()) : 0;
}

ocp::ProblemDimensions ContactImplicitProblem::Dimensions() const {
  ocp::ProblemDimensions d;
  d.nx = layout_.nx();
  d.nu = layout_.nu();
  d.nodes = nodes_;
  d.max_equalities = max_equalities_;
  d.max_inequalities = max_inequalities_;
  d.max_terminal_inequalities = 0;
  return d;
}

void ContactImplicitProblem::PrepareSolve(double t0) { t0_ = t0; }

Eigen::Vector3d TaskTargets::BaseReference(double t) const {
  if (!(base_speed > 0.0)) return base_position;
  const Eigen::Vector2d d = base_position.head<2>() - base_start.head<2>();
  const double length = d.norm(), travelled = base_speed * std::max(0.0, t - base_start_time);
  Eigen::Vector3d r = base_position;
  if (travelled < length) r.head<2>() = base_start.head<2>() + (travelled / length) * d;
  return r;
}

Eigen::Vector3d TaskTargets::BaseVelocityReference(double t) const {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  if (!(base_speed > 0.0) || t < base_start_time) return v;
  const Eigen::Vector2d d = base_position.head<2>() - base_start.head<2>();
  const double length = d.norm();
  if (length > 0.0 && base_speed * (t - base_start_time) < length) v.head<2>() = (base_speed / length) * d;
  return v;
}

namespace {
/// Where a reference moving from start towards target stands at time t: the fraction of the straight path
/// covered, its speed along the path, and the path length (fraction 1, length 0 without a ramp). A linear ramp
/// at `speed`; with settle > 0 its last speed * settle of distance is an exponential approach with time constant
/// settle (speed = remaining / settle).
struct RampState {
  double fraction = 1.0, speed = 0.0, length = 0.0;
};
RampState Ramp(const Eigen::VectorXd& start, const Eigen::VectorXd& target, double speed, double settle,
               double start_time, double t) {
  RampState r;
  if (!(speed > 0.0) || start.size() != target.size()) return r;
  r.length = (target - start).norm();
  if (!(r.length > 0.0)) return r;
  const double tau = std::max(0.0, t - start_time);
  if (!(settle > 0.0)) {
    r.fraction = std::min(1.0, speed * tau / r.length);
    r.speed = r.fraction < 1.0 ? speed : 0.0;
    return r;
  }
  const double tail = std::min(r.length, speed * settle);  // distance covered by the exponential approach
  const double linear_time = (r.length - tail) / speed;
  if (tau < linear_time) {
    r.fraction = speed * tau / r.length;
    r.speed = speed;
  } else {
    const double remaining = tail * std::exp(-(tau - linear_time) / settle);
    r.fraction = 1.0 - remaining / r.length;
    r.speed = remaining / settle;
  }
  return r;
}
}  // namespace

double TaskTargets::ObjectReference(int j, int i, double t) const {
  const RampState r = Ramp(object_start[j], object_position[j], object_speed[j], object_settle_time[j],
                           object_start_time[j], t);
  return r.fraction >= 1.0 ? object_position[j][i]
                           : object_start[j][i] + r.fraction * (object_position[j][i] - object_start[j][i]);
}

double TaskTargets::ObjectVelocityReference(int j, int i, double t) const {
  const RampState r = Ramp(object_start[j], object_position[j], object_speed[j], object_settle_time[j],
                           object_start_time[j], t);
  if (r.fraction >= 1.0 || t < object_start_time[j]) return object_velocity[j][i];
  return r.speed * (object_position[j][i] - object_start[j][i]) / r.length;
}

void ContactImplicitProblem::SetTargets(const TaskTargets& targets) {
  if (targets.object_position.size() != objects_.size() || targets.object_velocity.size() != objects_.size())
    throw std::invalid_argument("planner: task targets name " + std::to_string(targets.object_position.size()) +
                                " objects, the problem has " + std::to_string(objects_.size()));
  if (targets.object_start.size() != objects_.size() || targets.object_speed.size() != objects_.size() ||
      targets.object_start_time.size() != objects_.size() || targets.object_settle_time.size() != objects_.size())
    throw std::invalid_argument("planner: task targets: the object reference ramps name a different number of objects");
  for (size_t j = 0; j < objects_.size(); ++j)
    if (targets.object_position[j].size() != objects_[j]->Dofs() ||
        targets.object_velocity[j].size() != objects_[j]->Dofs() || targets.object_start[j].size() != objects_[j]->Dofs())
      throw std::invalid_argument("planner: target of object '" + config_.objects[j].id + "' has the wrong size");
  targets_ = targets;
}

void ContactImplicitProblem::SetGait(const Gait& gait) { gait_ = gait; }

StanceFlags ContactImplicitProblem::Stance(double t) const { return gait_.Stance(t); }

NodeModes ContactImplicitProblem::ModesAt(double t) const {
  NodeModes modes;
  modes.stance = gait_.Stance(t);
  modes.pair_closed.assign(layout_.NumPairs(), false);
  if (config_.contact_model == ContactModel::kMultiPhase)
    for (int k = 0; k < layout_.NumPairs(); ++k) modes.pair_closed[k] = t < config_.multi_phase_switch_time;
  return modes;
}

VectorXd ContactImplicitProblem::InitialState() const {
  VectorXd x = VectorXd::Zero(layout_.nx());
  x.segment<3>(Layout::kBasePosition) = config_.base_position;
  x.segment<3>(Layout::kBaseEuler) = config_.base_euler_zyx;
  x.segment(Layout::kJoints, layout_.NumJoints()) = nominal_joints_;
  for (int j = 0; j < layout_.NumObjects(); ++j) {
    x.segment(layout_.ObjectPosition(j), layout_.ObjectDofs(j)) = config_.objects[j].initial_position;
    x.segment(layout_.ObjectVelocity(j), layout_.ObjectDofs(j)) = config_.objects[j].initial_velocity;
  }
  return x;
}

VectorXd ContactImplicitProblem::StateFromMeasurement(const Vector3d& r, const Eigen::Quaterniond& orientation,
                                                      const Vector3d& v, const Vector3d& w, const VectorXd& qj,
                                                      const VectorXd& qdj, const std::vector<VectorXd>& object_q,
                                                      const std::vector<VectorXd>& object_v) const {
  const int na = layout_.NumJoints();
  if (qj.size() != na || qdj.size() != na)
    throw std::invalid_argument("planner: measured joints have " + std::to_string(qj.size()) + " entries, expected " +
                                std::to_string(na));
  if (object_q.size() != objects_.size() || object_v.size() != objects_.size())
    throw std::invalid_argument("planner: measured " + std::to_string(object_q.size()) + " objects, expected " +
                                std::to_string(objects_.size()));
  VectorXd x = VectorXd::Zero(layout_.nx());
  const Matrix3d R = orientation.normalized().toRotationMatrix();
  // ZYX Euler angles of R = Rz(yaw) Ry(pitch) Rx(roll).
  const Vector3d e(std::atan2(R(1, 0), R(0, 0)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)), std::atan2(R(2, 1), R(2, 2)));
  x.segment<3>(Layout::kBasePosition) = r;
  x.segment<3>(Layout::kBaseEuler) = e;
  x.segment(Layout::kJoints, na) = qj;
  Workspace& ws = *workspaces_.back();
  ws.q.head<3>() = r;
  ws.q.segment<4>(3) = Eigen::Quaterniond(R).coeffs();
  ws.q.tail(na) = qj;
  ws.v << v, w, qdj;
  x.segment<6>(Layout::kMomentum) = model::CentroidalMomentumMatrix(*model_, ws.data, ws.q) * ws.v;  // (2.6)
  for (int j = 0; j < layout_.NumObjects(); ++j) {
    const int n = layout_.ObjectDofs(j);
    if (object_q[j].size() != n || object_v[j].size() != n)
      throw std::invalid_argument("planner: object '" + config_.objects[j].id + "' measured with the wrong size");
    x.segment(layout_.ObjectPosition(j), n) = object_q[j];
    x.segment(layout_.ObjectVelocity(j), n) = object_v[j];
  }
  for (int s = 0; s < layout_.NumPreviousArmVelocities(); ++s) x[layout_.PreviousArmVelocity() + s] = qdj[arm_joints_[s]];
  return x;
}

VectorXd ContactImplicitProblem::StaticInput(double t) const {
  VectorXd u = VectorXd::Zero(layout_.nu());
  const StanceFlags stance = gait_.Stance(t);
  const int n_stance = static_cast<int>(std::count(stance.begin(), stance.end(), true));
  for (int i = 0; i < kNumFeet; ++i)
    if (stance[i] && n_stance > 0) u[layout_.GaitForce(i) + 2] = mass_ * 9.81 / n_stance;
  // A ball that starts in the gripper is held: it pushes the contact point down with its weight.
  for (int j = 0; j < layout_.NumObjects(); ++j) {
    const ObjectConfig& o = config_.objects[j];
    for (int i = 0; i < layout_.NumManipulationPoints(); ++i)
      if (o.kind == ObjectKind::kBall && o.attached_to == config_.manipulation_frames[i])
        u[layout_.ManipulationForce(layout_.Pair(i, j)) + 2] = -o.ball.mass * 9.81;
  }
  return u;
}

bool ContactImplicitProblem::EvaluateStage(int k, const VectorXd& x, const VectorXd& u, int worker,
                                           ocp::StageValues& out) {
  return Evaluate(t0_ + k * config_.dt, x, u, *workspaces_[worker], false, out, nullptr, k == 0);
}

bool ContactImplicitProblem::LinearizeStage(int k, const VectorXd& x, const VectorXd& u, int worker,
                                            ocp::StageApproximation& out) {
  return Evaluate(t0_ + k * config_.dt, x, u, *workspaces_[worker], true, out, &out, k == 0);
}

bool ContactImplicitProblem::EvaluateTerminal(const VectorXd& x, int worker, ocp::TerminalValues& out) {
  Workspace& ws = *workspaces_[worker];
  if (!RobotKinematics(x, ws.zero_joint_velocity, ws, false)) return false;
  double cost = 0.0;
  AddCost(t0_ + nodes_ * config_.dt, x, ws.zero_input, ws, false, config_.weights.terminal_scale, true, cost, nullptr,
          nullptr, nullptr, nullptr);
  out.cost = cost;
  return std::isfinite(cost);
}

bool ContactImplicitProblem::LinearizeTerminal(const VectorXd& x, int worker, ocp::TerminalApproximation& out) {
  Workspace& ws = *workspaces_[worker];
  if (!RobotKinematics(x, ws.zero_joint_velocity, ws, true)) return false;
  double cost = 0.0;
  AddCost(t0_ + nodes_ * config_.dt, x, ws.zero_input, ws, true, config_.weights.terminal_scale, true, cost, &out.q,
          nullptr, &out.Q, nullptr);
  out.cost = cost;
  return std::isfinite(cost) && out.q.allFinite();
}

bool ContactImplicitProblem::RobotKinematics(const VectorXd& x, const Eigen::Ref<const VectorXd>& vj, Workspace& ws,
                                             bool derivatives) const {
  const int na = layout_.NumJoints();
  if (!x.allFinite() || !vj.allFinite()) return false;  // (a diverged plant or iterate: report, never index with NaN)
  const Vector3d e = x.segment<3>(Layout::kBaseEuler);
  const Eigen::Quaterniond quat(RotationZyx<double>(e));
  ws.q.head<3>() = x.segment<3>(Layout::kBasePosition);
  ws.q.segment<4>(3) = quat.coeffs();  // x, y, z, w
  ws.q.tail(na) = x.segment(Layout::kJoints, na);

  // (2.6): base twist from the centroidal momentum, [v_B; omega_B] = A_b^{-1} (h_com - A_j v_j).
  const auto& A = model::CentroidalMomentumMatrix(*model_, ws.data, ws.q);
  ws.Ab = A.leftCols<6>();
  ws.lu.compute(ws.Ab);
  Vector6d rhs = x.segment<6>(Layout::kMomentum);
  rhs.noalias() -= A.rightCols(na) * vj;
  ws.v.head<6>() = ws.lu.solve(rhs);
  ws.v.tail(na) = vj;
  if (!ws.v.allFinite()) return false;
  ws.kin.Compute(ws.q, ws.v, ws.kd);
  const int nf = static_cast<int>(frames_.size());
  for (int f = 0; f < nf; ++f) ws.frame_velocity[f].noalias() = ws.kd.frame_jacobian[f] * ws.v;
  if (!derivatives) return true;

  ws.T = EulerRateToOmega<double>(e);
  ws.Ab_inv = ws.lu.inverse();
  // d v_B = A_b^{-1} (d h - A_j d v_j - dh_dq dq)   (dh_dq = d(A(q) v)/dq at fixed v)
  ws.dvb_dx.setZero();
  ws.dvb_dx.leftCols<6>() = ws.Ab_inv;
  ws.tmp6.noalias() = -ws.Ab_inv * ws.kd.dh_dq;
  TangentToState(ws.tmp6, ws.T, na, ws.dvb_dx);
  ws.dvb_du.setZero();
  ws.dvb_du.middleCols(layout_.JointVelocity(), na).noalias() = -ws.Ab_inv * ws.kd.A.rightCols(na);

  for (int f = 0; f < nf; ++f) {
    const auto& J = ws.kd.frame_jacobian[f];
    ws.dr_dx[f].setZero();
    TangentToState(J, ws.T, na, ws.dr_dx[f]);
    // v_F = J(q) v:  d v_F = d(J v)/dq dq + J_base d v_B + J_joints d v_j
    ws.dvf_dx[f].setZero();
    TangentToState(ws.kd.frame_dvel_dq[f], ws.T, na, ws.dvf_dx[f]);
    ws.dvf_dx[f].noalias() += J.leftCols<6>() * ws.dvb_dx;
    ws.dvf_du[f].noalias() = J.leftCols<6>() * ws.dvb_du;
    ws.dvf_du[f].middleCols(layout_.JointVelocity(), na) += J.rightCols(na);
  }
  ws.dcom_dx.setZero();
  TangentToState(ws.kd.dcom_dq, ws.T, na, ws.dcom_dx);
  return true;
}

bool ContactImplicitProblem::Evaluate(double t, const VectorXd& x, const VectorXd& u, Workspace& ws, bool deriv,
                                      ocp::StageValues& out, ocp::StageApproximation* ap, bool initial_node) const {
  const int na = layout_.NumJoints();
  const double dt = config_.dt;
  if (!u.allFinite()) return false;
  if (!RobotKinematics(x, u.segment(layout_.JointVelocity(), na), ws, deriv)) return false;
  const auto& kd = ws.kd;
  const Vector3d com = kd.com;
  const Vector3d e = x.segment<3>(Layout::kBaseEuler);
  // Mode schedule at t without allocation: stance feet from the gait, the baseline's prescribed contact phase.
  const StanceFlags stance = gait_.Stance(t);
  const bool prescribed_closed = config_.contact_model == ContactModel::kMultiPhase && t < config_.multi_phase_switch_time;

  // ---- pair quantities (2.12)-(2.14) ----------------------------------------------------------------------------
  for (int k = 0; k < layout_.NumPairs(); ++k) {
    const int j = layout_.PairObject(k), f = manipulation_frame_[layout_.PairPoint(k)];
    ContactKinematics contact{kd.frame_position[f], ws.frame_velocity[f], u.segment<3>(layout_.ManipulationForce(k))};
    objects_[j]->EvaluatePair(x.data() + layout_.ObjectPosition(j), x.data() + layout_.ObjectVelocity(j), contact,
                              ws.pairs[k]);
    if (objects_[j]->IsGeometric()) ws.pairs[k].gap -= ManipulationRadius(layout_.PairPoint(k));
  }

  // ---- flow map f(x, u) ----------------------------------------------------------------------------------------
  VectorXd& fl = ws.f;
  fl.setZero();
  if (deriv) {
    ws.fx.setZero();
    ws.fu.setZero();
  }
  // (2.5) centroidal momentum rate.
  fl.segment<3>(0) = mass_ * model_->gravity();
  auto add_force = [&](int frame, int force_index) {
    const Vector3d F = u.segment<3>(force_index);
    const Vector3d r = kd.frame_position[frame] - com;
    fl.segment<3>(0) += F;
    fl.segment<3>(3) += r.cross(F);
    if (!deriv) return;
    ws.fu.block<3, 3>(0, force_index).setIdentity();
    ws.fu.block<3, 3>(3, force_index) = Skew(r);
    ws.tmp3x.noalias() = ws.dr_dx[frame] - ws.dcom_dx;
    ws.fx.middleRows<3>(3).noalias() -= Skew(F) * ws.tmp3x;
  };
  for (int i = 0; i < kNumFeet; ++i) add_force(foot_frame_[i], layout_.GaitForce(i));
  for (int k = 0; k < layout_.NumPairs(); ++k)
    add_force(manipulation_frame_[layout_.PairPoint(k)], layout_.ManipulationForce(k));
  // (2.6) base pose rate.
  const Vector3d omega = ws.v.segment<3>(3);
  fl.segment<3>(Layout::kBasePosition) = ws.v.head<3>();
  fl.segment<3>(Layout::kBaseEuler) = OmegaToEulerRate<double>(e, omega);
  // (2.7) joint rates.
  fl.segment(Layout::kJoints, na) = u.segment(layout_.JointVelocity(), na);
  if (deriv) {
    ws.T_inv = ws.T.inverse();
    ws.fx.middleRows<3>(Layout::kBasePosition) = ws.dvb_dx.topRows<3>();
    ws.fu.middleRows<3>(Layout::kBasePosition) = ws.dvb_du.topRows<3>();
    ws.fx.middleRows<3>(Layout::kBaseEuler).noalias() = ws.T_inv * ws.dvb_dx.bottomRows<3>();
    ws.fx.block<3, 3>(Layout::kBaseEuler, Layout::kBaseEuler) += OmegaToEulerRateDerivative(e, omega);
    ws.fu.middleRows<3>(Layout::kBaseEuler).noalias() = ws.T_inv * ws.dvb_du.bottomRows<3>();
    ws.fu.block(Layout::kJoints, layout_.JointVelocity(), na, na).setIdentity();
  }
  // Previous arm joint velocities: x_next = v_a,k, written as the Euler step of (v_a,k - v_a,prev) / dt.
  for (int s = 0; s < layout_.NumPreviousArmVelocities(); ++s) {
    const int im = layout_.PreviousArmVelocity() + s, iu = layout_.JointVelocity() + arm_joints_[s];
    fl[im] = (u[iu] - x[im]) / dt;
    if (deriv) {
      ws.fx(im, im) = -1.0 / dt;
      ws.fu(im, iu) = 1.0 / dt;
    }
  }
  // (2.18) object dynamics.
  for (int j = 0; j < layout_.NumObjects(); ++j) {
    const int n = layout_.ObjectDofs(j), iq = layout_.ObjectPosition(j), iv = layout_.ObjectVelocity(j);
    FreeDynamics& fd = ws.free[j];
    objects_[j]->EvaluateFree(x.data() + iq, x.data() + iv, fd);
    PairQuantities::VecN Q = -fd.bias;
    for (int i = 0; i < layout_.NumManipulationPoints(); ++i) Q += ws.pairs[layout_.Pair(i, j)].generalized_force;
    fl.segment(iq, n) = x.segment(iv, n);
    fl.segment(iv, n).noalias() = fd.inverse_mass * Q;
    if (!deriv) continue;
    ws.fx.block(iq, iv, n, n).setIdentity();
    PairQuantities::MatN dQ_dq = -fd.dbias_dq;
    for (int i = 0; i < layout_.NumManipulationPoints(); ++i) {
      const int k = layout_.Pair(i, j), f = manipulation_frame_[i];
      const PairQuantities& pq = ws.pairs[k];
      dQ_dq += pq.dQ_dq;
      ws.tmpnx.topRows(n).noalias() = pq.dQ_dr * ws.dr_dx[f];
      ws.fx.middleRows(iv, n).noalias() += fd.inverse_mass * ws.tmpnx.topRows(n);
      ws.fu.block(iv, layout_.ManipulationForce(k), n, 3).noalias() += fd.inverse_mass * pq.dQ_df;
    }
    ws.fx.block(iv, iq, n, n).noalias() += fd.inverse_mass * dQ_dq;
    ws.fx.block(iv, iv, n, n).noalias() -= fd.inverse_mass * fd.dbias_dv;
  }
  if (!fl.allFinite()) return false;
  // Explicit Euler: x_{k+1} = x_k + dt f(x_k, u_k).
  out.x_next = x + dt * fl;
  if (deriv) {
    ap->A = dt * ws.fx;
    ap->A.diagonal().array() += 1.0;
    ap->B = dt * ws.fu;
  }

  // ---- equality constraints: gait (2.9) and relaxed complementarity (2.11) -----------------------------------
  int ne = 0;
  for (int i = 0; i < kNumFeet; ++i) {
    const int f = foot_frame_[i];
    const int fi = layout_.GaitForce(i);
    if (stance[i]) {  // no slip: v_i = 0
      out.g.segment<3>(ne) = ws.frame_velocity[f];
      if (deriv) {
        ap->C.middleRows<3>(ne) = ws.dvf_dx[f];
        ap->D.middleRows<3>(ne) = ws.dvf_du[f];
      }
      ne += 3;
    } else {  // swing: v_i . n = v*(t), f_g,i = 0
      out.g[ne] = ws.frame_velocity[f].z() - gait_.SwingNormalVelocity(i, t);
      if (deriv) {
        ap->C.row(ne) = ws.dvf_dx[f].row(2);
        ap->D.row(ne) = ws.dvf_du[f].row(2);
      }
      ++ne;
      out.g.segment<3>(ne) = u.segment<3>(fi);
      if (deriv) ap->D.block<3, 3>(ne, fi).setIdentity();
      ne += 3;
    }
  }
  for (int k = 0; k < layout_.NumPairs(); ++k) {
    const int j = layout_.PairObject(k), f = manipulation_frame_[layout_.PairPoint(k)];
    const int n = layout_.ObjectDofs(j), iq = layout_.ObjectPosition(j), iv = layout_.ObjectVelocity(j);
    const int fk = layout_.ManipulationForce(k), sk = layout_.Slack(k);
    const PairQuantities& pq = ws.pairs[k];
    if (config_.contact_model == ContactModel::kMultiPhase) {
      // Baseline of 3.4.2: prescribed closed contact (no relative motion) then open contact (no force).
      if (prescribed_closed) {
        if (objects_[j]->Kind() == ObjectKind::kBall) {
          out.g.segment<3>(ne) = ws.frame_velocity[f] - x.segment<3>(iv);
          if (deriv) {
            ap->C.middleRows<3>(ne) = ws.dvf_dx[f];
            ap->C.block<3, 3>(ne, iv) -= Eigen::Matrix3d::Identity();
            ap->D.middleRows<3>(ne) = ws.dvf_du[f];
          }
          ne += 3;
        } else {
          out.g[ne] = pq.gap_rate;
          if (deriv) {
            ws.row_x.setZero();
            ws.row_x.segment(iq, n) = pq.dgaprate_dq;
            ws.row_x.segment(iv, n) = pq.dgaprate_dv;
            ws.row_x.noalias() += pq.dgaprate_dr * ws.dr_dx[f];
            ws.row_x.noalias() += pq.dgaprate_drdot * ws.dvf_dx[f];
            ap->C.row(ne) = ws.row_x;
            ap->D.row(ne).noalias() = pq.dgaprate_drdot * ws.dvf_du[f];
          }
          ++ne;
        }
      } else {
        out.g.segment<3>(ne) = u.segment<3>(fk);
        if (deriv) ap->D.block<3, 3>(ne, fk).setIdentity();
        ne += 3;
      }
      out.g.segment<2>(ne) = u.segment<2>(sk);  // slacks unused
      if (deriv) ap->D.block<2, 2>(ne, sk).setIdentity();
      ne += 2;
      continue;
    }
    if (KnownOpen(initial_node ? 0 : 1, k)) {
      // A contact known open (the first node's measured gap, or a ball thrown for good): (2.11) holds exactly,
      // f_m = 0 and p = 0 (linear in u; the slack relaxation is for the predicted contact changes).
      out.g.segment<3>(ne) = u.segment<3>(fk);
      out.g.segment<2>(ne + 3) = u.segment<2>(sk);
      if (deriv) {
        ap->D.block<3, 3>(ne, fk).setIdentity();
        ap->D.block<2, 2>(ne + 3, sk).setIdentity();
      }
      ne += 5;
      continue;
    }
    if (objects_[j]->IsGeometric()) {
      // Frictionless hard contact with a surface: the manipulation force acts along the normal only, so the
      // complementarity on lambda (2.11) governs the whole force (no force at a distance through tangential parts).
      out.g.segment<2>(ne) = pq.tangential_force;
      if (deriv) {
        ap->C.block(ne, iq, 2, n) = pq.dtangential_dq;
        ap->D.block<2, 3>(ne, fk) = pq.dtangential_df;
      }
      ne += 2;
    }
    const double phi = pq.gap, lambda = pq.normal_force, phidot = pq.gap_rate;
    // phi lambda - p1 = 0
    out.g[ne] = phi * lambda - u[sk];
    // phidot lambda - p2 = 0
    out.g[ne + 1] = phidot * lambda - u[sk + 1];
    if (deriv) {
      // d(phi lambda) = lambda d phi + phi d lambda
      ws.row_x.setZero();
      ws.row_x.segment(iq, n) = lambda * pq.dgap_dq + phi * pq.dlambda_dq;
      ws.row_x.noalias() += lambda * pq.dgap_dr * ws.dr_dx[f];
      ap->C.row(ne) = ws.row_x;
      ap->D.block<1, 3>(ne, fk) = phi * pq.dlambda_df;
      ap->D(ne, sk) = -1.0;
      ws.row_x.setZero();
      ws.row_x.segment(iq, n) = lambda * pq.dgaprate_dq + phidot * pq.dlambda_dq;
      ws.row_x.segment(iv, n) = lambda * pq.dgaprate_dv;
      ws.row_x.noalias() += (lambda * pq.dgaprate_dr) * ws.dr_dx[f];
      ws.row_x.noalias() += (lambda * pq.dgaprate_drdot) * ws.dvf_dx[f];
      ap->C.row(ne + 1) = ws.row_x;
      ws.row_u.noalias() = (lambda * pq.dgaprate_drdot) * ws.dvf_du[f];
      ws.row_u.segment<3>(fk) += phidot * pq.dlambda_df;
      ws.row_u[sk + 1] -= 1.0;
      ap->D.row(ne + 1) = ws.row_u;
    }
    ne += 2;
  }
  out.num_equalities = ne;

  // ---- inequality constraints h >= 0 ---------------------------------------------------------------------------
  int ni = 0;
  const auto& cs = config_.constraints;
  for (int i = 0; i < kNumFeet; ++i) {  // smoothed friction cone (2.9)
    if (!stance[i]) continue;
    const int fi = layout_.GaitForce(i);
    const double fxv = u[fi], fyv = u[fi + 1], fzv = u[fi + 2];
    const double s = std::sqrt(fxv * fxv + fyv * fyv + cs.friction_epsilon * cs.friction_epsilon);
    out.h[ni] = cs.friction_coefficient * fzv - s;
    if (deriv) {
      ap->Hu(ni, fi) = -fxv / s;
      ap->Hu(ni, fi + 1) = -fyv / s;
      ap->Hu(ni, fi + 2) = cs.friction_coefficient;
    }
    ++ni;
  }
  std::fill(ws.gap_rows.begin(), ws.gap_rows.end(), -1);
  for (int k = 0; k < layout_.NumPairs(); ++k) {
    const int j = layout_.PairObject(k), f = manipulation_frame_[layout_.PairPoint(k)];
    if (config_.contact_model == ContactModel::kMultiPhase) continue;
    if (!objects_[j]->IsGeometric()) continue;
    const int n = layout_.ObjectDofs(j), iq = layout_.ObjectPosition(j);
    const int fk = layout_.ManipulationForce(k);
    const PairQuantities& pq = ws.pairs[k];
    // phi >= 0 (no penetration), lambda >= 0 (no pulling) (2.11)
    out.h[ni] = pq.gap;
    out.h[ni + 1] = pq.normal_force;
    if (deriv) {
      ap->Hx.row(ni).segment(iq, n) = pq.dgap_dq;
      ap->Hx.row(ni).noalias() += pq.dgap_dr * ws.dr_dx[f];
      ap->Hx.row(ni + 1).segment(iq, n) = pq.dlambda_dq;
      ap->Hu.block<1, 3>(ni + 1, fk) = pq.dlambda_df;
    }
    ws.gap_rows[k] = ni;
    if (objects_[j]->HasContactFrame()) {
      // The panel is finite: outside its frame the contact point may pass the panel's plane (e.g. the arm above a
      // low door reaching a door behind it). phi + k o >= 0, o = smoothed distance outside the frame (softplus of
      // each edge distance), so the constraint is phi >= 0 on the panel and relaxes beyond its edges.
      const Eigen::Vector2d size = objects_[j]->ContactFrameSize();
      const double m = objects_[j]->FrameMargin();
      const double edge[4] = {m - pq.frame_coordinates[0], pq.frame_coordinates[0] - (size[0] - m),
                              -pq.frame_coordinates[2], pq.frame_coordinates[2] - size[1]};
      const int coordinate[4] = {0, 0, 2, 2};
      const double sign[4] = {-1.0, 1.0, -1.0, 1.0};
      for (int e = 0; e < 4; ++e) {
        const double a = edge[e] / kPanelEdgeSmoothing;
        const double softplus = a > 30 ? edge[e] : kPanelEdgeSmoothing * std::log1p(std::exp(a));
        out.h[ni] += kPanelEdgeRelaxation * softplus;
        if (!deriv) continue;
        const double slope = kPanelEdgeRelaxation * sign[e] / (1.0 + std::exp(-a));
        const int c = coordinate[e];
        ap->Hx.row(ni).segment(iq, n) += slope * pq.dframe_dq.row(c);
        ap->Hx.row(ni).noalias() += (slope * pq.dframe_dr.row(c)) * ws.dr_dx[f];
      }
    }
    ni += 2;
    if (cs.complementarity_bound > 0.0) {
      // Scholtes' relaxation of (2.11): phi lambda <= eps, so the pushing force vanishes with the gap (the
      // penalised slack p1 alone let a single real-time iteration push from several centimetres away).
      out.h[ni] = cs.complementarity_bound - pq.gap * pq.normal_force;
      if (deriv) {
        ws.row_x.setZero();
        ws.row_x.segment(iq, n) = -(pq.normal_force * pq.dgap_dq + pq.gap * pq.dlambda_dq);
        ws.row_x.noalias() -= (pq.normal_force * pq.dgap_dr) * ws.dr_dx[f];
        ap->Hx.row(ni) = ws.row_x;
        ap->Hu.block<1, 3>(ni, fk) = -pq.gap * pq.dlambda_df;
      }
      ++ni;
    }
    if (cs.door_frame && objects_[j]->HasContactFrame()) {
      // Door-frame constraint (2.10): lambda * (s - m)(w - m - s) / w >= 0 and the same for the height, so a
      // pushing force is only possible with the contact point inside the frame.
      const Eigen::Vector2d size = objects_[j]->ContactFrameSize();
      const double m = objects_[j]->FrameMargin();
      const double lambda = pq.normal_force;
      for (int axis = 0; axis < 2; ++axis) {
        const int c = axis == 0 ? 0 : 2;  // frame x (along the panel) and z (height)
        const double w = size[axis];
        const double s = pq.frame_coordinates[c];
        const double window = (s - m) * (w - m - s) / w;
        out.h[ni] = lambda * window;
        if (deriv) {
          const double dwindow = (w - 2.0 * s) / w;
          ws.row_x.setZero();
          ws.row_x.segment(iq, n) = window * pq.dlambda_dq + lambda * dwindow * pq.dframe_dq.row(c);
          ws.row_x.noalias() += (lambda * dwindow) * pq.dframe_dr.row(c) * ws.dr_dx[f];
          ap->Hx.row(ni) = ws.row_x;
          ap->Hu.block<1, 3>(ni, fk) = window * pq.dlambda_df;
        }
        ++ni;
      }
    }
  }
  if (cs.arm_torque_limits && !arm_joints_.empty()) {
    // Arm torque limits (2.10): -tau_max <= g(q) + J_m^T f_m <= tau_max, with f_m the force the arm applies
    // (here f on the robot, so tau = g(q) - J^T f), static as in the thesis.
    ws.point_forces.setZero();
    for (int k = 0; k < layout_.NumPairs(); ++k)
      ws.point_forces.col(layout_.PairPoint(k)) += u.segment<3>(layout_.ManipulationForce(k));
    ws.torque.Compute(ws.q, ws.point_model_frames.data(), ws.point_forces);
    for (size_t s = 0; s < arm_joints_.size(); ++s) {
      const int row = static_cast<int>(s);
      const double tau = ws.torque.tau[row], limit = cs.arm_torque_scale * model_->effort_limit()[arm_joints_[s]];
      out.h[ni] = limit - tau;
      out.h[ni + 1] = limit + tau;
      if (deriv) {
        ap->Hx.row(ni).setZero();
        TangentToState(-ws.torque.dtau_dq.row(row), ws.T, na, ap->Hx.row(ni));
        ap->Hx.row(ni + 1) = -ap->Hx.row(ni);
        for (int k = 0; k < layout_.NumPairs(); ++k) {
          const int fk = layout_.ManipulationForce(k), c = layout_.PairPoint(k);
          ap->Hu.block<1, 3>(ni, fk) = -ws.torque.dtau_df.block<1, 3>(row, 3 * c);
          ap->Hu.block<1, 3>(ni + 1, fk) = ws.torque.dtau_df.block<1, 3>(row, 3 * c);
        }
      }
      ni += 2;
    }
  }
  out.num_inequalities = ni;

  // ---- cost (2.4) ------------------------------------------------------------------------------------------------
  double cost = 0.0;
  AddCost(t, x, u, ws, deriv, dt, false, cost, deriv ? &ap->q : nullptr, deriv ? &ap->r : nullptr,
          deriv ? &ap->Q : nullptr, deriv ? &ap->R : nullptr);
  // Arm joint accelerations: dt w |(v_a,k - v_a,prev) / dt|^2. The arm is kinematic in (2.3); without this term a
  // plan may change an arm joint's velocity by any amount from one node to the next at no cost, which the real arm,
  // with its inertia and torque limits, cannot follow (docs/planner.md, "Arm joint accelerations").
  if (layout_.NumPreviousArmVelocities() > 0) {
    const double wa = config_.weights.arm_joint_acceleration / dt;
    for (int s = 0; s < layout_.NumPreviousArmVelocities(); ++s) {
      const int im = layout_.PreviousArmVelocity() + s, iu = layout_.JointVelocity() + arm_joints_[s];
      const double dv = u[iu] - x[im];
      cost += wa * dv * dv;
      if (!deriv) continue;
      ap->r[iu] += 2.0 * wa * dv;
      ap->q[im] -= 2.0 * wa * dv;
      ap->R(iu, iu) += 2.0 * wa;
      ap->Q(im, im) += 2.0 * wa;
      ap->P(iu, im) -= 2.0 * wa;
    }
  }
  if (config_.contact_model == ContactModel::kComplementarity)
    for (int k = 0; k < layout_.NumPairs(); ++k)
      if (!objects_[layout_.PairObject(k)]->IsGeometric()) AddPointMassContactCost(k, x, u, ws, deriv, dt, cost, ap);
  const double wp = dt * config_.weights.penetration;
  if (config_.contact_model == ContactModel::kComplementarity && wp > 0.0) {
    for (int k = 0; k < layout_.NumPairs(); ++k) {
      const int row = ws.gap_rows[k];
      if (row < 0 || out.h[row] >= 0.0) continue;
      // w min(0, phi)^2 on the gap row of (2.11) (with the panel-edge relaxation), Gauss-Newton Hessian.
      const double phi = out.h[row];
      cost += wp * phi * phi;
      if (!deriv) continue;
      ap->q.noalias() += (2.0 * wp * phi) * ap->Hx.row(row).transpose();
      ap->Q.noalias() += (2.0 * wp) * ap->Hx.row(row).transpose() * ap->Hx.row(row);
    }
  }
  const double wa = dt * config_.weights.approach_speed;
  if (config_.contact_model == ContactModel::kComplementarity && wa > 0.0) {
    // Approach speed near a planar object: w exp(-phi / l) min(0, phidot)^2. The arm is kinematic in (2.3) (joint
    // velocities are inputs), so nothing else prices the momentum a real arm brings into the contact.
    const double ell = config_.weights.approach_distance;
    for (int k = 0; k < layout_.NumPairs(); ++k) {
      const int row = ws.gap_rows[k];
      if (row < 0) continue;
      const PairQuantities& pq = ws.pairs[k];
      const double m = std::min(0.0, pq.gap_rate);
      if (m == 0.0) continue;
      const double e = std::exp(-std::max(0.0, out.h[row]) / ell);
      cost += wa * e * m * m;
      if (!deriv) continue;
      const int j = layout_.PairObject(k), f = manipulation_frame_[layout_.PairPoint(k)];
      const int n = layout_.ObjectDofs(j), iq = layout_.ObjectPosition(j), iv = layout_.ObjectVelocity(j);
      ws.row_x.setZero();
      ws.row_x.segment(iq, n) = pq.dgaprate_dq;
      ws.row_x.segment(iv, n) = pq.dgaprate_dv;
      ws.row_x.noalias() += pq.dgaprate_dr * ws.dr_dx[f];
      ws.row_x.noalias() += pq.dgaprate_drdot * ws.dvf_dx[f];
      ws.row_u.noalias() = pq.dgaprate_drdot * ws.dvf_du[f];
      const double g = 2.0 * wa * e * m, hh = 2.0 * wa * e;  // d/dphidot; Gauss-Newton weight
      ap->q.noalias() += g * ws.row_x.transpose();
      if (out.h[row] > 0.0) ap->q.noalias() += (-wa * e * m * m / ell) * ap->Hx.row(row).transpose();
      ap->r.noalias() += g * ws.row_u.transpose();
      ap->Q.noalias() += hh * ws.row_x.transpose() * ws.row_x;
      ap->R.noalias() += hh * ws.row_u.transpose() * ws.row_u;
      ap->P.noalias() += hh * ws.row_u.transpose() * ws.row_x;
    }
  }
  out.cost = cost;
  return std::isfinite(cost) && out.g.head(ne).allFinite() && out.h.head(ni).allFinite();
}

void ContactImplicitProblem::AddCost(double t, const VectorXd& x, const VectorXd& u, Workspace& ws, bool deriv,
                                     double scale, bool state_only, double& cost, VectorXd* gq, VectorXd* gr,
                                     MatrixXd* Hq, MatrixXd* Hr) const {
  const int na = layout_.NumJoints();
  const auto& w = config_.weights;
  const auto& alpha = targets_.alpha;
  // Each term is scale * weight * residual^2, gradient 2 scale weight residual J, Gauss-Newton 2 scale weight J^T J.
  auto diagonal_state = [&](int index, double weight, double residual) {
    cost += scale * weight * residual * residual;
    if (!deriv) return;
    (*gq)[index] += 2.0 * scale * weight * residual;
    (*Hq)(index, index) += 2.0 * scale * weight;
  };
  auto diagonal_input = [&](int index, double weight, double residual) {
    cost += scale * weight * residual * residual;
    if (!deriv) return;
    (*gr)[index] += 2.0 * scale * weight * residual;
    (*Hr)(index, index) += 2.0 * scale * weight;
  };

  // alpha1: end-effector pose.
  if (alpha[0] != 0.0) {
    const int f = ee_frame_;
    const Vector3d ep = ws.kd.frame_position[f] - targets_.ee_position;
    const Vector3d zeta = LogSo3(ws.kd.frame_rotation[f] * targets_.ee_rotation.transpose());
    cost += scale * alpha[0] * (ep.dot(w.ee_position.cwiseProduct(ep)) + zeta.dot(w.ee_orientation.cwiseProduct(zeta)));
    if (deriv) {
      const Eigen::Matrix3d Wp = (2.0 * scale * alpha[0]) * w.ee_position.asDiagonal();
      const Eigen::Matrix3d Wo = (2.0 * scale * alpha[0]) * w.ee_orientation.asDiagonal();
      ws.tmp3x.setZero();
      TangentToState(ws.kd.frame_angular_jacobian[f], ws.T, na, ws.tmp3x);
      const Eigen::Matrix3d Jl_inv = LeftJacobianInverseSo3(zeta);
      ws.tmp3x2.noalias() = Jl_inv * ws.tmp3x;  // d zeta / dx
      const Eigen::Vector3d wp = Wp * ep, wo = Wo * zeta;
      gq->noalias() += ws.dr_dx[f].transpose() * wp;
      gq->noalias() += ws.tmp3x2.transpose() * wo;
      ws.tmp3x.noalias() = Wp * ws.dr_dx[f];
      Hq->noalias() += ws.dr_dx[f].transpose() * ws.tmp3x;
      ws.tmp3x.noalias() = Wo * ws.tmp3x2;
      Hq->noalias() += ws.tmp3x2.transpose() * ws.tmp3x;
    }
  }
  // alpha2: robot state x_r = (h_com, q_b, q_j).
  if (alpha[1] != 0.0) {
    const double a = alpha[1];
    // Linear momentum about its reference m v*(t) of a moving base reference (zero otherwise), angular about zero.
    const Vector3d momentum_reference = mass_ * targets_.BaseVelocityReference(t);
    for (int i = 0; i < 6; ++i)
      diagonal_state(Layout::kMomentum + i, a * w.momentum[i], x[Layout::kMomentum + i] - (i < 3 ? momentum_reference[i] : 0.0));
    const Vector3d base_reference = targets_.BaseReference(t);
    for (int i = 0; i < 3; ++i) {
      diagonal_state(Layout::kBasePosition + i, a * w.base[i], x[Layout::kBasePosition + i] - base_reference[i]);
      diagonal_state(Layout::kBaseEuler + i, a * w.base[3 + i], x[Layout::kBaseEuler + i] - targets_.base_euler_zyx[i]);
    }
    const StanceFlags stance_now = gait_.Stance(t);
    for (int i = 0; i < na; ++i) {
      const bool arm = std::find(arm_joints_.begin(), arm_joints_.end(), i) != arm_joints_.end();
      // A lifted leg is a manipulator (paw-up): its posture is regularised like the arm's, not held at stance.
      const bool lifted = joint_leg_[i] >= 0 && !stance_now[joint_leg_[i]];
      diagonal_state(Layout::kJoints + i, a * (arm ? w.arm_joint : (lifted ? w.lifted_leg_joint : w.leg_joint)),
                     x[Layout::kJoints + i] - nominal_joints_[i]);
    }
  }
  // alpha3: objects.
  if (alpha[2] != 0.0) {
    for (int j = 0; j < layout_.NumObjects(); ++j) {
      const auto& oc = config_.objects[j];
      for (int i = 0; i < layout_.ObjectDofs(j); ++i) {
        diagonal_state(layout_.ObjectPosition(j) + i, alpha[2] * oc.position_weight,
                       x[layout_.ObjectPosition(j) + i] - targets_.ObjectReference(j, i, t));
        diagonal_state(layout_.ObjectVelocity(j) + i, alpha[2] * oc.velocity_weight,
                       x[layout_.ObjectVelocity(j) + i] - targets_.ObjectVelocityReference(j, i, t));
      }
    }
  }
  if (!state_only && alpha[2] != 0.0)  // running landing-point term of thrown objects
    for (int j = 0; j < layout_.NumObjects(); ++j) {
      const auto& oc = config_.objects[j];
      if (oc.kind == ObjectKind::kBall && oc.landing_weight > 0.0 && t >= oc.landing_time - 1e-9)
        AddBallLandingCost(j, x, scale * alpha[2] * oc.landing_weight, deriv, cost, gq, Hq);
    }
  if (state_only && alpha[2] != 0.0) {
    // Terminal cost on where each object comes to rest if left alone after the horizon (the value of the free
    // motion beyond T): a door without spring coasts to theta + I v / d. Without this term a 1 s horizon is shorter
    // than the door's decay time I / d and the planner pushes too hard.
    for (int j = 0; j < layout_.NumObjects(); ++j) {
      const auto& oc = config_.objects[j];
      if (oc.kind == ObjectKind::kBall) {
        if (t >= oc.landing_time - 1e-9) AddBallLandingCost(j, x, scale * alpha[2] * oc.RestWeight(), deriv, cost, gq, Hq);
        continue;
      }
      if (oc.kind != ObjectKind::kDoor || oc.door.stiffness > 0.0 || !(oc.door.damping > 0.0)) continue;
      const double coast = oc.door.HingeInertia() / oc.door.damping;
      const int iq = layout_.ObjectPosition(j), iv = layout_.ObjectVelocity(j);
      // Compared with where the reference will be after the coast time (the target once a ramp has arrived).
      const double e = x[iq] + coast * x[iv] - targets_.ObjectReference(j, 0, t + coast);
      const double w = scale * alpha[2] * oc.RestWeight();
      cost += w * e * e;
      if (deriv) {
        (*gq)[iq] += 2 * w * e;
        (*gq)[iv] += 2 * w * e * coast;
        (*Hq)(iq, iq) += 2 * w;
        (*Hq)(iq, iv) += 2 * w * coast;
        (*Hq)(iv, iq) += 2 * w * coast;
        (*Hq)(iv, iv) += 2 * w * coast * coast;
      }
    }
  }
  // Simple bounds as separable relaxed-barrier terms (the solver's penalty, applied here in O(n) with a diagonal
  // Hessian instead of as dense inequality rows): joint position limits and the arm joint velocity limits (2.10).
  const auto& cs = config_.constraints;
  auto bound = [&](double h, double sign, int index, bool input) {  // h = sign * (value - limit) >= 0
    const ocp::PenaltyValue b = ocp::RelaxedBarrier(h, cs.bound_barrier_mu, cs.bound_barrier_delta);
    cost += b.value;
    if (!deriv) return;
    if (input) {
      (*gr)[index] += sign * b.d1;
      (*Hr)(index, index) += b.d2;
    } else {
      (*gq)[index] += sign * b.d1;
      (*Hq)(index, index) += b.d2;
    }
  };
  if (!state_only && cs.joint_position_limits)
    for (int a = 0; a < na; ++a) {
      if (!std::isfinite(joint_lower_[a]) || !std::isfinite(joint_upper_[a])) continue;
      const int ix = Layout::kJoints + a;
      bound(x[ix] - joint_lower_[a], 1.0, ix, false);
      bound(joint_upper_[a] - x[ix], -1.0, ix, false);
    }
  if (!state_only && cs.arm_velocity_limits)
    for (int a : arm_joints_) {
      const int iu = layout_.JointVelocity() + a;
      bound(joint_velocity_limit_[a] - u[iu], -1.0, iu, true);
      bound(joint_velocity_limit_[a] + u[iu], 1.0, iu, true);
    }
  if (state_only) return;
  // Inputs: gait forces about the static weight share, manipulation forces, joint velocities and slacks about 0.
  const StanceFlags stance = gait_.Stance(t);
  const int n_stance = static_cast<int>(std::count(stance.begin(), stance.end(), true));
  for (int i = 0; i < kNumFeet; ++i) {
    const int fi = layout_.GaitForce(i);
    const double fz_ref = (stance[i] && n_stance > 0) ? mass_ * 9.81 / n_stance : 0.0;
    diagonal_input(fi, w.gait_force, u[fi]);
    diagonal_input(fi + 1, w.gait_force, u[fi + 1]);
    diagonal_input(fi + 2, w.gait_force, u[fi + 2] - fz_ref);
  }
  for (int k = 0; k < layout_.NumPairs(); ++k) {
    // Pair k = j n_mp + i (2.18): contact point i = k mod n_mp.
    const size_t point = static_cast<size_t>(k % std::max(1, layout_.NumManipulationPoints()));
    const double r = w.manipulation_force * (point < w.manipulation_force_scale.size() ? w.manipulation_force_scale[point] : 1.0);
    for (int i = 0; i < 3; ++i) diagonal_input(layout_.ManipulationForce(k) + i, r, u[layout_.ManipulationForce(k) + i]);
  }
  for (int i = 0; i < na; ++i) {
    const bool arm = std::find(arm_joints_.begin(), arm_joints_.end(), i) != arm_joints_.end();
    diagonal_input(layout_.JointVelocity() + i, arm ? w.arm_joint_velocity : w.leg_joint_velocity,
                   u[layout_.JointVelocity() + i]);
  }
  for (int k = 0; k < layout_.NumPairs(); ++k)
    for (int i = 0; i < 2; ++i) {
      const int is = layout_.Slack(k) + i;
      // Point-mass pairs: the slack penalty is carried by AddPointMassContactCost (same value, full-rank
      // Gauss-Newton Hessian); a small weight keeps the slack itself regularised.
      const bool point_mass = !objects_[layout_.PairObject(k)]->IsGeometric() &&
                              config_.contact_model == ContactModel::kComplementarity;
      const double ws_k = config_.objects[layout_.PairObject(k)].SlackWeight(w.slack);
      diagonal_input(is, point_mass ? kPointMassSlackRegularization * ws_k : ws_k, u[is]);
      // Smoothed l1 penalty on the slack: an exact penalty, so a small force at a distance (small p) is not cheap
      // the way it is under the quadratic term alone. w1 (sqrt(p^2 + e^2) - e).
      if (w.slack_l1 > 0.0) {
        const double e = w.slack_l1_smoothing, p = u[is], r = std::sqrt(p * p + e * e);
        cost += scale * w.slack_l1 * (r - e);
        if (deriv) {
          (*gr)[is] += scale * w.slack_l1 * p / r;
          (*Hr)(is, is) += scale * w.slack_l1 * e * e / (r * r * r);
        }
      }
    }
}

void ContactImplicitProblem::AddPointMassContactCost(int k, const VectorXd& x, const VectorXd& u, Workspace& ws,
                                                     bool deriv, double scale, double& cost,
                                                     ocp::StageApproximation* ap) const {
  // Slack penalty of a point-mass pair (2.11) with the gap (2.14) phi = |r_eo| and lambda = |f| (pulling allowed):
  // w (p1^2 + p2^2) with p1 = phi lambda, p2 = phidot lambda. Written as the squared Frobenius norms of
  //   E1 = r_eo f^T,  E2 = rdot_eo f^T      (|E1| = |r_eo| |f| = |p1|; |E2| = |rdot_eo| |f| >= |p2|)
  // whose Gauss-Newton Hessian is full rank in r_eo while the ball is held (f != 0) and in f once it is released
  // (r_eo != 0). The norms' linearisations vanish at r_eo = 0 and at f = 0: with w p1^2 alone the LQ model sees a
  // separating ball, and a force at a distance, as free, and the solver pushes the ball from afar.
  const int j = layout_.PairObject(k), fr = manipulation_frame_[layout_.PairPoint(k)];
  const int iq = layout_.ObjectPosition(j), iv = layout_.ObjectVelocity(j), fk = layout_.ManipulationForce(k);
  const Vector3d F = u.segment<3>(fk);
  const Vector3d d = ws.kd.frame_position[fr] - x.segment<3>(iq);
  // Relative velocity against the ball's velocity at the end of the step, v_o + dt vdot_o: an impulsive force
  // at a node where ball and hand coincide would otherwise go unpenalised (the ball leaves only at the next node),
  // and the ball could be "thrown" by force alone with the hand at rest (no impulsive acceleration in contact).
  const double h = config_.dt;
  const Vector3d dd = ws.frame_velocity[fr] - x.segment<3>(iv) - h * ws.f.segment<3>(iv);
  for (int b = 0; b < 3; ++b) {
    ws.res.segment<3>(3 * b) = d * F[b];
    ws.res.segment<3>(9 + 3 * b) = dd * F[b];
  }
  const double w = scale * config_.objects[j].SlackWeight(config_.weights.slack);
  cost += w * ws.res.squaredNorm();
  if (!deriv) return;
  ws.res_x.setZero();
  ws.res_u.setZero();
  for (int b = 0; b < 3; ++b) {
    auto rx1 = ws.res_x.middleRows<3>(3 * b);
    rx1 = F[b] * ws.dr_dx[fr];
    rx1.middleCols<3>(iq) -= F[b] * Matrix3d::Identity();
    auto rx2 = ws.res_x.middleRows<3>(9 + 3 * b);
    rx2 = F[b] * ws.dvf_dx[fr];
    rx2.middleCols<3>(iv) -= F[b] * Matrix3d::Identity();
    rx2.noalias() -= (h * F[b]) * ws.fx.middleRows<3>(iv);
    ws.res_u.block<3, 1>(3 * b, fk + b) = d;
    ws.res_u.middleRows<3>(9 + 3 * b) = F[b] * ws.dvf_du[fr];
    ws.res_u.middleRows<3>(9 + 3 * b).noalias() -= (h * F[b]) * ws.fu.middleRows<3>(iv);
    ws.res_u.block<3, 1>(9 + 3 * b, fk + b) += dd;
  }
  ap->q.noalias() += (2.0 * w) * ws.res_x.transpose() * ws.res;
  ap->r.noalias() += (2.0 * w) * ws.res_u.transpose() * ws.res;
  ap->Q.noalias() += (2.0 * w) * ws.res_x.transpose() * ws.res_x;
  ap->R.noalias() += (2.0 * w) * ws.res_u.transpose() * ws.res_u;
  ap->P.noalias() += (2.0 * w) * ws.res_u.transpose() * ws.res_x;
}

void ContactImplicitProblem::AddBallLandingCost(int j, const VectorXd& x, double w, bool deriv, double& cost,
                                                VectorXd* gq, MatrixXd* Hq) const {
  // Ballistic landing point of the free ball on the plane z = radius: t* = (vz + S) / g, S = sqrt(vz^2 + 2 g dz),
  // L = c_xy + v_xy t*; cost w |L - target_xy|^2 (Gauss-Newton Hessian).
  const double g = 9.81, radius = config_.objects[j].ball.radius;
  const int iq = layout_.ObjectPosition(j), iv = layout_.ObjectVelocity(j);
  const double dz = std::max(x[iq + 2] - radius, 0.0), vz = x[iv + 2];
  const double S = std::sqrt(vz * vz + 2 * g * dz) + 1e-9;
  const double t = (vz + S) / g;
  const Eigen::Vector2d e = x.segment<2>(iq) + t * x.segment<2>(iv) - targets_.object_position[j].head<2>();
  cost += w * e.squaredNorm();
  if (!deriv) return;
  const double dt_dvz = (1.0 + vz / S) / g, dt_dz = (x[iq + 2] > radius) ? 1.0 / S : 0.0;
  Eigen::Matrix<double, 2, 6> J = Eigen::Matrix<double, 2, 6>::Zero();  // w.r.t. (c, v)
  for (int a = 0; a < 2; ++a) {
    J(a, a) = 1.0;
    J(a, 3 + a) = t;
    J(a, 2) = x[iv + a] * dt_dz;
    J(a, 5) = x[iv + a] * dt_dvz;
  }
  const Eigen::Matrix<double, 6, 1> grad = 2 * w * J.transpose() * e;
  const Eigen::Matrix<double, 6, 6> hess = 2 * w * J.transpose() * J;
  const int idx[6] = {iq, iq + 1, iq + 2, iv, iv + 1, iv + 2};
  for (int a = 0; a < 6; ++a) {
    (*gq)[idx[a]] += grad[a];
    for (int b = 0; b < 6; ++b) (*Hq)(idx[a], idx[b]) += hess(a, b);
  }
}

void ContactImplicitProblem::SetPreviousArmVelocities(const VectorXd& u, VectorXd& x) const {
  for (int s = 0; s < layout_.NumPreviousArmVelocities(); ++s)
    x[layout_.PreviousArmVelocity() + s] = u[layout_.JointVelocity() + arm_joints_[s]];
}

bool ContactImplicitProblem::Flow(double t, const VectorXd& x, const VectorXd& u, VectorXd& xdot) const {
  Workspace& ws = *workspaces_.back();
  ocp::StageValues values;
  values.x_next.setZero(layout_.nx());
  values.g.setZero(max_equalities_);
  values.h.setZero(max_inequalities_);
  const bool ok = Evaluate(t, x, u, ws, false, values, nullptr, false);
  xdot = ws.f;
  return ok;
}

void ContactImplicitProblem::Diagnose(const VectorXd& x, const VectorXd& u, std::vector<PairDiagnostics>& out) const {
  Workspace& ws = *workspaces_.back();
  out.assign(layout_.NumPairs(), PairDiagnostics{});
  if (!RobotKinematics(x, u.segment(layout_.JointVelocity(), layout_.NumJoints()), ws, false)) return;
  for (int k = 0; k < layout_.NumPairs(); ++k) {
    const int j = layout_.PairObject(k), f = manipulation_frame_[layout_.PairPoint(k)];
    ContactKinematics contact{ws.kd.frame_position[f], ws.frame_velocity[f], u.segment<3>(layout_.ManipulationForce(k))};
    objects_[j]->EvaluatePair(x.data() + layout_.ObjectPosition(j), x.data() + layout_.ObjectVelocity(j), contact,
                              ws.pairs[k]);
    if (objects_[j]->IsGeometric()) ws.pairs[k].gap -= ManipulationRadius(layout_.PairPoint(k));
    const PairQuantities& pq = ws.pairs[k];
    PairDiagnostics& d = out[k];
    d.gap = pq.gap;
    d.gap_rate = pq.gap_rate;
    d.normal_force = pq.normal_force;
    d.slack1 = u[layout_.Slack(k)];
    d.slack2 = u[layout_.Slack(k) + 1];
    d.complementarity = pq.gap * pq.normal_force;
    d.contact_position = contact.position;
    d.force = contact.force;
    d.frame_coordinates = pq.frame_coordinates;
  }
}

void ContactImplicitProblem::ObserveMeasuredState(const VectorXd& x) {
  const int npairs = layout_.NumPairs();
  std::fill(open_at_first_node_.begin(), open_at_first_node_.end(), 0);
  if (config_.contact_model != ContactModel::kComplementarity) return;
  Workspace& ws = *workspaces_.back();
  if (!RobotKinematics(x, ws.zero_joint_velocity, ws, false)) return;
  for (int k = 0; k < npairs; ++k) {
    const int j = layout_.PairObject(k), f = manipulation_frame_[layout_.PairPoint(k)];
    ContactKinematics contact{ws.kd.frame_position[f], ws.frame_velocity[f], Vector3d::Zero()};
    objects_[j]->EvaluatePair(x.data() + layout_.ObjectPosition(j), x.data() + layout_.ObjectVelocity(j), contact,
                              ws.pairs[k]);
    if (objects_[j]->IsGeometric()) ws.pairs[k].gap -= ManipulationRadius(layout_.PairPoint(k));
    const double open_gap = config_.constraints.open_contact_gap;
    open_at_first_node_[k] = open_gap > 0.0 && ws.pairs[k].gap > open_gap;
  }
  for (int j = 0; j < layout_.NumObjects(); ++j) {
    const double release_gap = config_.objects[j].release_gap;
    if (release_gap <= 0.0 || released_[j]) continue;
    bool all_apart = true;
    for (int i = 0; i < layout_.NumManipulationPoints(); ++i)
      all_apart = all_apart && ws.pairs[layout_.Pair(i, j)].gap > release_gap;
    released_[j] = all_apart;
  }
}

bool ContactImplicitProblem::KnownOpen(int k, int pair) const {
  return released_[layout_.PairObject(pair)] || (k == 0 && open_at_first_node_[pair]);
}

bool ContactImplicitProblem::ZeroKnownOpenContacts(int k, VectorXd& u) const {
  bool changed = false;
  for (int pair = 0; pair < layout_.NumPairs(); ++pair) {
    if (!KnownOpen(k, pair)) continue;
    changed = changed || !u.segment<3>(layout_.ManipulationForce(pair)).isZero(0.0) ||
              !u.segment<2>(layout_.Slack(pair)).isZero(0.0);
    u.segment<3>(layout_.ManipulationForce(pair)).setZero();
    u.segment<2>(layout_.Slack(pair)).setZero();
  }
  return changed;
}

Vector3d ContactImplicitProblem::FramePosition(const VectorXd& x, const std::string& frame) const {
  Workspace& ws = *workspaces_.back();
  RobotKinematics(x, ws.zero_joint_velocity, ws, false);
  auto it = std::find(frames_.begin(), frames_.end(), frame);
  if (it == frames_.end()) throw std::invalid_argument("planner: frame '" + frame + "' is not a planner frame");
  return ws.kd.frame_position[it - frames_.begin()];
}

}  // namespace alma::planner
