#pragma once
// The joint driver's hardware abstraction: one small interface, implemented by the Bullet simulator backend
// (`backend: sim`, over DDS topics of the sim component, see docs/sim.md) and later by the CAN backend (hw/).
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace alma::joint_driver {

/// One measurement of all joints (n each) and the base IMU, at time stamp_ns (sim or wall clock).
struct Measurement {
  std::uint64_t stamp_ns = 0;
  std::uint64_t seq = 0;  ///< backend sample counter (simulator step in lockstep)
  Eigen::VectorXd q, qd, tau;
  bool imu_valid = false;
  double imu_orientation[4] = {0, 0, 0, 1};  ///< R_IB as (x, y, z, w)
  double imu_angular_velocity[3] = {0, 0, 0};
  double imu_linear_acceleration[3] = {0, 0, 0};
  explicit Measurement(int n = 0) : q(Eigen::VectorXd::Zero(n)), qd(Eigen::VectorXd::Zero(n)), tau(Eigen::VectorXd::Zero(n)) {}
};

class Backend {
 public:
  virtual ~Backend() = default;
  /// Called for every new measurement by backends that push samples (event driven); see SetListener.
  using Listener = void (*)(void* context, const Measurement& m);
  /// Event-driven backends call the listener on every sample (the driver runs its law there); polling backends
  /// ignore it and the driver calls Read() at its rate.
  virtual bool EventDriven() const = 0;
  virtual void SetListener(Listener listener, void* context) = 0;
  /// Latest measurement; false before the first one. Real-time safe.
  virtual bool Read(Measurement& out) = 0;
  /// Sends motor torques (n) answering measurement `seq`. Real-time safe; false if the bus refused.
  virtual bool Write(const Eigen::Ref<const Eigen::VectorXd>& tau, std::uint64_t seq) = 0;
};

}  // namespace alma::joint_driver
