// Registers the planner with the component registry of the `alma` executable (launch files: type planner).
#include "alma/planner/planner_component.hpp"
#include "alma/runtime/registry.hpp"

ALMA_REGISTER_COMPONENT(alma::planner::PlannerComponent, "planner",
                        "contact-implicit MPC: RobotState, ObjectState, TaskReference, GaitCommand -> MpcPlan");
