// Type supports, JSON printers and helpers for every alma::msg message.
#include "alma/runtime/introspection.hpp"
#include "alma/runtime/messages.hpp"

#include "alma/msg/ComponentStatusPubSubTypes.h"
#include "alma/msg/GaitCommandPubSubTypes.h"
#include "alma/msg/GraspPubSubTypes.h"
#include "alma/msg/ImuPubSubTypes.h"
#include "alma/msg/JointCommandPubSubTypes.h"
#include "alma/msg/JointStatePubSubTypes.h"
#include "alma/msg/MpcPlanPubSubTypes.h"
#include "alma/msg/ObjectStatePubSubTypes.h"
#include "alma/msg/RobotStatePubSubTypes.h"
#include "alma/msg/SimClockPubSubTypes.h"
#include "alma/msg/TaskReferencePubSubTypes.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>
#include <ctime>
#include <tuple>
#include <utility>

#define ALMA_DEFINE_MESSAGE(T, PubSubT)                                                              \
  const ::alma::runtime::TypeSupport& alma::runtime::MessageTraits<T>::Support() {                   \
    static const ::alma::runtime::TypeSupport support{                                              \
        #T, []() -> eprosima::fastdds::dds::TopicDataType* { return new PubSubT(); }};               \
    return support;                                                                                  \
  }

// The DDS type name fastddsgen registers is "alma::msg::X"; #T spells it the same way.
ALMA_DEFINE_MESSAGE(alma::msg::Imu, alma::msg::ImuPubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::JointState, alma::msg::JointStatePubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::JointCommand, alma::msg::JointCommandPubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::RobotState, alma::msg::RobotStatePubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::ObjectState, alma::msg::ObjectStatePubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::GaitCommand, alma::msg::GaitCommandPubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::TaskReference, alma::msg::TaskReferencePubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::MpcPlan, alma::msg::MpcPlanPubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::ComponentStatus, alma::msg::ComponentStatusPubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::SimClock, alma::msg::SimClockPubSubType)
ALMA_DEFINE_MESSAGE(alma::msg::Grasp, alma::msg::GraspPubSubType)

// The IDL writes array bounds as literals (fastddsgen 2.3 cannot use constants there): check them here.
namespace {
template <class A>
constexpr size_t Size() { return std::tuple_size<std::decay_t<A>>::value; }
using alma::msg::JointCommand, alma::msg::JointState, alma::msg::RobotState, alma::msg::ObjectState;
static_assert(Size<decltype(std::declval<JointState>().q())>() == alma::msg::NUM_JOINTS);
static_assert(Size<decltype(std::declval<JointState>().fault())>() == alma::msg::NUM_JOINTS);
static_assert(Size<decltype(std::declval<JointCommand>().kd())>() == alma::msg::NUM_JOINTS);
static_assert(Size<decltype(std::declval<JointCommand>().mode())>() == alma::msg::NUM_JOINTS);
static_assert(Size<decltype(std::declval<RobotState>().qd())>() == alma::msg::NUM_JOINTS);
static_assert(Size<decltype(std::declval<RobotState>().contact())>() == alma::msg::NUM_CONTACTS);
static_assert(Size<decltype(std::declval<RobotState>().contact_force())>() == 3 * alma::msg::NUM_CONTACTS);
static_assert(Size<decltype(std::declval<ObjectState>().objects())>() == alma::msg::MAX_OBJECTS);
static_assert(Size<decltype(std::declval<alma::msg::ObjectEntry>().q())>() == alma::msg::MAX_OBJECT_DOF);
static_assert(Size<decltype(std::declval<alma::msg::GaitSpec>().phase_offset())>() == alma::msg::NUM_LEGS);
static_assert(Size<decltype(std::declval<alma::msg::TaskReference>().objects())>() == alma::msg::MAX_OBJECT_TARGETS);
static_assert(Size<decltype(std::declval<alma::msg::ObjectTarget>().v())>() == alma::msg::MAX_OBJECT_DOF);
}  // namespace

namespace alma::runtime {

void FillHeader(alma::msg::MessageHeader& header, uint64_t stamp_ns, uint64_t seq, const char* frame_id) {
  header.stamp_ns(stamp_ns);
  header.seq(seq);
  auto& frame = header.frame_id();
  frame.fill('\0');
  if (frame_id != nullptr) std::strncpy(frame.data(), frame_id, frame.size() - 1);
}

std::string FrameId(const alma::msg::MessageHeader& header) {
  const auto& frame = header.frame_id();
  return std::string(frame.data(), strnlen(frame.data(), frame.size()));
}

uint64_t SteadyNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<uint64_t>(ts.tv_nsec);
}

uint64_t WallNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<uint64_t>(ts.tv_nsec);
}

namespace {
using nlohmann::json;

template <size_t N>
std::string CharArray(const std::array<char, N>& chars) {
  return std::string(chars.data(), strnlen(chars.data(), N));
}

json J(const alma::msg::MessageHeader& h) {
  return {{"stamp_ns", h.stamp_ns()}, {"seq", h.seq()}, {"frame_id", CharArray(h.frame_id())}};
}
json J(const alma::msg::Imu& m) {
  return {{"header", J(m.header())},
          {"orientation", m.orientation()},
          {"angular_velocity", m.angular_velocity()},
          {"linear_acceleration", m.linear_acceleration()},
          {"orientation_valid", m.orientation_valid()}};
}
json J(const alma::msg::JointState& m) {
  return {{"header", J(m.header())}, {"q", m.q()}, {"qd", m.qd()}, {"tau", m.tau()}, {"fault", m.fault()}};
}
json J(const alma::msg::JointCommand& m) {
  return {{"header", J(m.header())}, {"mode", m.mode()},     {"q_des", m.q_des()}, {"qd_des", m.qd_des()},
          {"tau_ff", m.tau_ff()},    {"kp", m.kp()},         {"kd", m.kd()}};
}
json J(const alma::msg::RobotState& m) {
  return {{"header", J(m.header())},
          {"base_position", m.base_position()},
          {"base_orientation", m.base_orientation()},
          {"base_linear_velocity", m.base_linear_velocity()},
          {"base_angular_velocity", m.base_angular_velocity()},
          {"q", m.q()},
          {"qd", m.qd()},
          {"tau", m.tau()},
          {"contact", m.contact()},
          {"contact_force", m.contact_force()},
          {"valid", m.valid()}};
}
json J(const alma::msg::ObjectEntry& o) {
  const size_t nq = std::min<size_t>(o.nq(), o.q().size()), nv = std::min<size_t>(o.nv(), o.v().size());
  return {{"id", o.id()},
          {"kind", o.kind()},
          {"name", CharArray(o.name())},
          {"nq", o.nq()},
          {"nv", o.nv()},
          {"q", std::vector<double>(o.q().begin(), o.q().begin() + nq)},
          {"v", std::vector<double>(o.v().begin(), o.v().begin() + nv)},
          {"estimated", o.estimated()}};
}
json J(const alma::msg::ObjectState& m) {
  json objects = json::array();
  for (size_t i = 0; i < std::min<size_t>(m.count(), m.objects().size()); ++i) objects.push_back(J(m.objects()[i]));
  return {{"header", J(m.header())}, {"count", m.count()}, {"objects", objects}};
}
json J(const alma::msg::GaitSpec& g) {
  return {{"type", g.type()},
          {"paw_leg", g.paw_leg()},
          {"period", g.period()},
          {"duty_factor", g.duty_factor()},
          {"phase_offset", g.phase_offset()}};
}
json J(const alma::msg::GaitCommand& m) {
  return {{"header", J(m.header())}, {"gait", J(m.gait())}, {"start_ns", m.start_ns()}};
}
json J(const alma::msg::ObjectTarget& o) {
  const size_t nq = std::min<size_t>(o.nq(), o.q().size()), nv = std::min<size_t>(o.nv(), o.v().size());
  return {{"object_id", o.object_id()},
          {"nq", o.nq()},
          {"nv", o.nv()},
          {"q", std::vector<double>(o.q().begin(), o.q().begin() + nq)},
          {"v", std::vector<double>(o.v().begin(), o.v().begin() + nv)}};
}
json J(const alma::msg::TaskReference& m) {
  json objects = json::array();
  for (size_t i = 0; i < std::min<size_t>(m.object_count(), m.objects().size()); ++i) {
    objects.push_back(J(m.objects()[i]));
  }
  return {{"header", J(m.header())},
          {"alpha", m.alpha()},
          {"ee_position", m.ee_position()},
          {"ee_orientation", m.ee_orientation()},
          {"base_position", m.base_position()},
          {"base_orientation", m.base_orientation()},
          {"base_linear_velocity", m.base_linear_velocity()},
          {"base_angular_velocity", m.base_angular_velocity()},
          {"object_count", m.object_count()},
          {"objects", objects},
          {"gait", J(m.gait())},
          {"valid_from_ns", m.valid_from_ns()}};
}
json J(const alma::msg::MpcPlan& m) {
  return {{"header", J(m.header())},
          {"t0_ns", m.t0_ns()},
          {"dt", m.dt()},
          {"nodes", m.nodes()},
          {"nx", m.nx()},
          {"nu", m.nu()},
          {"x", m.x()},
          {"u", m.u()},
          {"foot_contact", m.foot_contact()},
          {"manip_contact", m.manip_contact()},
          {"has_gains", m.has_gains()},
          {"gain_nodes", m.gain_nodes()},
          {"gains", m.gains()},
          {"solver_status", m.solver_status()},
          {"iterations", m.iterations()},
          {"cost", m.cost()},
          {"solve_time_ms", m.solve_time_ms()}};
}
const char* StateName(alma::msg::LifecycleState s) {
  switch (s) {
    case alma::msg::LIFECYCLE_UNCONFIGURED: return "unconfigured";
    case alma::msg::LIFECYCLE_INACTIVE: return "inactive";
    case alma::msg::LIFECYCLE_ACTIVE: return "active";
    case alma::msg::LIFECYCLE_FINALIZED: return "finalized";
    case alma::msg::LIFECYCLE_ERROR_PROCESSING: return "error_processing";
  }
  return "unknown";
}
json J(const alma::msg::ComponentStatus& m) {
  return {{"header", J(m.header())},
          {"name", m.name().to_string()},
          {"type", m.type().to_string()},
          {"pid", m.pid()},
          {"state", StateName(m.state())},
          {"rate_hz", m.rate_hz()},
          {"cycles", m.cycles()},
          {"overruns", m.overruns()},
          {"loop_median_us", m.loop_median_us()},
          {"loop_max_us", m.loop_max_us()},
          {"wakeup_late_max_us", m.wakeup_late_max_us()},
          {"error_code", m.error_code()},
          {"last_error", m.last_error().to_string()}};
}
json J(const alma::msg::Grasp& m) {
  return {{"header", J(m.header())},
          {"object_id", m.object_id()},
          {"name", CharArray(m.name())},
          {"frame", CharArray(m.frame())},
          {"state", m.state() == alma::msg::GRASP_HELD ? "held" : m.state() == alma::msg::GRASP_RELEASED ? "released" : "unknown"}};
}
json J(const alma::msg::SimClock& m) {
  return {{"header", J(m.header())},
          {"sim_time_ns", m.sim_time_ns()},
          {"step", m.step()},
          {"step_size", m.step_size()},
          {"real_time_factor", m.real_time_factor()},
          {"paused", m.paused()}};
}

template <class T>
std::string ToJsonString(const void* sample, int indent) {
  return J(*static_cast<const T*>(sample)).dump(indent < 0 ? -1 : indent);
}

template <class T>
MessageInfo Info() {
  return {MessageTraits<T>::Support().type_name, &MessageTraits<T>::Support(), &ToJsonString<T>};
}
}  // namespace

const std::vector<MessageInfo>& AllMessages() {
  static const std::vector<MessageInfo> all = {
      Info<alma::msg::Imu>(),          Info<alma::msg::JointState>(),    Info<alma::msg::JointCommand>(),
      Info<alma::msg::RobotState>(),   Info<alma::msg::ObjectState>(),   Info<alma::msg::GaitCommand>(),
      Info<alma::msg::TaskReference>(), Info<alma::msg::MpcPlan>(),      Info<alma::msg::ComponentStatus>(),
      Info<alma::msg::SimClock>(),     Info<alma::msg::Grasp>()};
  return all;
}

const MessageInfo* FindMessage(const std::string& name) {
  for (const auto& info : AllMessages()) {
    if (info.type_name == name) return &info;
    const auto pos = info.type_name.rfind("::");
    if (pos != std::string::npos && info.type_name.substr(pos + 2) == name) return &info;
  }
  return nullptr;
}

GenericSubscription::GenericSubscription(Participant& participant, const std::string& topic, const MessageInfo& info,
                                         QosProfile qos, Callback callback)
    : callback_(std::move(callback)),
      handle_(std::make_unique<detail::ReaderHandle>(participant, topic, *info.support, qos,
                                                     &GenericSubscription::Sink, this)) {}

void GenericSubscription::Sink(void* context, const void* sample) {
  auto* self = static_cast<GenericSubscription*>(context);
  if (self->callback_) self->callback_(sample);
}

}  // namespace alma::runtime
