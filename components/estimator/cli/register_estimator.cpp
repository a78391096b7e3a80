// Registers the estimator with the component registry of the `alma` executable (launch files: type estimator).
#include "alma/estimator/estimator_component.hpp"
#include "alma/runtime/registry.hpp"

ALMA_REGISTER_COMPONENT(alma::estimator::EstimatorComponent, "estimator",
                        "base state (linear Kalman filter) and open-loop door: Imu, JointState -> RobotState, ObjectState");
