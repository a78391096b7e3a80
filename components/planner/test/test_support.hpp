#pragma once
// Shared set-up for the planner tests: ALMA C with a door in front of the arm.
#include "alma/model/model.hpp"
#include "alma/planner/contact_implicit_problem.hpp"

#include <memory>
#include <string>

namespace alma::planner::test {

inline std::string AlmaCUrdf() { return std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf"; }

inline std::shared_ptr<const model::Model> AlmaC() {
  static auto model =
      std::make_shared<const model::Model>(model::Model::FromUrdfFile(AlmaCUrdf(), model::ModelOptions::AlmaC()));
  return model;
}

inline ObjectConfig Door(const std::string& id, double hinge_x, double stiffness) {
  ObjectConfig o;
  o.id = id;
  o.kind = ObjectKind::kDoor;
  o.door.hinge_position = Eigen::Vector3d(hinge_x, -0.45, 0.0);
  o.door.yaw = 1.5707963;  // panel along +y from the hinge, normal towards -x (the robot)
  o.door.width = 0.9;
  o.door.mass = 8.0;
  o.door.stiffness = stiffness;
  o.door.damping = 2.0;
  o.initial_position = Eigen::VectorXd::Zero(1);
  o.initial_velocity = Eigen::VectorXd::Zero(1);
  o.target_position = Eigen::VectorXd::Constant(1, 0.5);
  o.target_velocity = Eigen::VectorXd::Zero(1);
  return o;
}

inline ObjectConfig Ball(const std::string& id) {
  ObjectConfig o;
  o.id = id;
  o.kind = ObjectKind::kBall;
  o.initial_position = Eigen::Vector3d(0.8, 0.0, 0.9);
  o.initial_velocity = Eigen::Vector3d::Zero();
  o.target_position = Eigen::Vector3d(2.5, 0.0, 0.05);
  o.target_velocity = Eigen::Vector3d::Zero();
  return o;
}

inline PlannerConfig DoorConfig(std::vector<std::string> contacts = {"ARM_EE"}, int doors = 1) {
  PlannerConfig c;
  c.urdf_path = AlmaCUrdf();
  c.manipulation_frames = std::move(contacts);
  for (int d = 0; d < doors; ++d) c.objects.push_back(Door("door" + std::to_string(d), 0.9 + 0.1 * d, 5.0));
  c.horizon = 0.5;
  c.dt = 0.05;
  return c;
}

/// Sizes every block of a stage approximation to the problem's maxima (what the solver does).
inline void Allocate(const ocp::ProblemDimensions& d, ocp::StageApproximation& a) {
  a.x_next.setZero(d.nx);
  a.g.setZero(d.max_equalities);
  a.h.setZero(d.max_inequalities);
  a.A.setZero(d.nx, d.nx);
  a.B.setZero(d.nx, d.nu);
  a.q.setZero(d.nx);
  a.r.setZero(d.nu);
  a.Q.setZero(d.nx, d.nx);
  a.R.setZero(d.nu, d.nu);
  a.P.setZero(d.nu, d.nx);
  a.C.setZero(d.max_equalities, d.nx);
  a.D.setZero(d.max_equalities, d.nu);
  a.Hx.setZero(d.max_inequalities, d.nx);
  a.Hu.setZero(d.max_inequalities, d.nu);
  a.num_equalities = a.num_inequalities = 0;
  a.cost = 0;
}

}  // namespace alma::planner::test
