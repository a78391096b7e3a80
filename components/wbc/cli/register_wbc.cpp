// Registers the whole-body controller with the component registry of the `alma` executable (type wbc).
#include "alma/runtime/registry.hpp"
#include "alma/wbc/wbc_component.hpp"

ALMA_REGISTER_COMPONENT(alma::wbc::WbcComponent, "wbc",
                        "whole-body controller: MpcPlan + RobotState -> hierarchical QP -> JointCommand (2.19)");
