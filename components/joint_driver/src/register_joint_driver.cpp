// Registers the joint driver with the component registry of the `alma` executable (launch files: type joint_driver).
#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/runtime/registry.hpp"

ALMA_REGISTER_COMPONENT(alma::joint_driver::JointDriverComponent, "joint_driver",
                        "joint driver: JointCommand -> joint law (2.19) -> backend (sim); JointState, Imu");
