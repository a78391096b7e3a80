// `alma bench estimator [--json] [--samples N]`: time of one StateEstimator::Update() (FK, gravity, 4 foot and
// the arm Jacobians, the 18-state Kalman update) and of LinearKalmanFilter::Update() alone, on ALMA C standing.
#include "alma/cli/registry.hpp"
#include "alma/estimator/estimator_component.hpp"
#include "alma/estimator/state_estimator.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <vector>

namespace alma::estimator {
namespace {

nlohmann::json Stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  const auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))]; };
  return {{"median", at(0.5)}, {"p99", at(0.99)}, {"max", v.back()}, {"mean", sum / v.size()}};
}

template <class F>
double TimeUs(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

void AddBenchEstimator(CLI::App& parent) {
  auto* cmd = parent.add_subcommand("estimator", "state estimator update times (Release build)");
  static bool json = false;
  static int samples = 20000;
  static std::string urdf;
  cmd->add_flag("--json", json, "print JSON");
  cmd->add_option("--samples", samples, "updates per case")->check(CLI::Range(10, 10000000));
  cmd->add_option("--urdf", urdf, "robot URDF (default: config/robot/alma_c.urdf)");
  cmd->callback([] {
    auto model = std::make_shared<const model::Model>(model::Model::FromUrdfFile(
        urdf.empty() ? EstimatorComponent::DefaultUrdf() : urdf, model::ModelOptions::AlmaC()));
    EstimatorParameters ep;
    ep.contact_source = ContactSource::kForce;
    ep.foot_radius = 0.03;
    StateEstimator est(model, ep);
    ImuSample imu;
    JointSample joints;
    for (int leg = 0; leg < 4; ++leg) {
      joints.q[3 * leg + 1] = leg < 2 ? 0.6 : -0.6;
      joints.q[3 * leg + 2] = leg < 2 ? -1.2 : 1.2;
    }
    const std::array<bool, 4> stance{{true, true, true, true}};
    std::vector<double> full, filter_only;
    full.reserve(samples);
    filter_only.reserve(samples);
    for (int k = 0; k < samples; ++k) {
      joints.q[1] = 0.6 + 1e-3 * (k % 7);  // vary the input a little
      full.push_back(TimeUs([&] { est.Update(imu, joints, stance); }));
    }
    LinearKalmanFilter f{ep.kalman};
    KalmanInput in;
    for (int i = 0; i < 4; ++i) {
      in.foot_relative_position[i] = Eigen::Vector3d(i < 2 ? 0.35 : -0.35, i % 2 ? -0.2 : 0.2, -0.5);
      in.foot_relative_velocity[i].setZero();
    }
    f.InitializeFromKinematics(in);
    for (int k = 0; k < samples; ++k) filter_only.push_back(TimeUs([&] { f.Update(in); }));
    const nlohmann::json out = {{"state_estimator_update_us", Stats(full)}, {"kalman_update_us", Stats(filter_only)},
                                {"samples", samples}};
    if (json) {
      std::cout << out.dump() << std::endl;
    } else {
      std::cout << out.dump(2) << std::endl;
    }
  });
}

ALMA_CLI_COMMAND("bench", AddBenchEstimator);

}  // namespace
}  // namespace alma::estimator
