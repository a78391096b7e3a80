#pragma once
// All alma::msg messages (generated from idl/), usable with Publisher<T> and Subscription<T>.
#include "alma/runtime/message_traits.hpp"

#include "alma/msg/ComponentStatus.h"
#include "alma/msg/GaitCommand.h"
#include "alma/msg/Grasp.h"
#include "alma/msg/Imu.h"
#include "alma/msg/JointCommand.h"
#include "alma/msg/JointState.h"
#include "alma/msg/MpcPlan.h"
#include "alma/msg/ObjectState.h"
#include "alma/msg/RobotState.h"
#include "alma/msg/SimClock.h"
#include "alma/msg/TaskReference.h"

#include <cstdint>
#include <string>

ALMA_DECLARE_MESSAGE(alma::msg::Imu);
ALMA_DECLARE_MESSAGE(alma::msg::JointState);
ALMA_DECLARE_MESSAGE(alma::msg::JointCommand);
ALMA_DECLARE_MESSAGE(alma::msg::RobotState);
ALMA_DECLARE_MESSAGE(alma::msg::ObjectState);
ALMA_DECLARE_MESSAGE(alma::msg::GaitCommand);
ALMA_DECLARE_MESSAGE(alma::msg::TaskReference);
ALMA_DECLARE_MESSAGE(alma::msg::MpcPlan);
ALMA_DECLARE_MESSAGE(alma::msg::ComponentStatus);
ALMA_DECLARE_MESSAGE(alma::msg::SimClock);
ALMA_DECLARE_MESSAGE(alma::msg::Grasp);

namespace alma::runtime {

/// Fills a message header: stamp (ns), sequence number and frame id (truncated to fit, NUL-terminated).
void FillHeader(alma::msg::MessageHeader& header, uint64_t stamp_ns, uint64_t seq, const char* frame_id);
/// The frame id of a header as a string.
std::string FrameId(const alma::msg::MessageHeader& header);
/// Nanoseconds of CLOCK_MONOTONIC (steady) and CLOCK_REALTIME (wall).
uint64_t SteadyNowNs();
uint64_t WallNowNs();

}  // namespace alma::runtime
