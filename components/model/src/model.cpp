// URDF (urdfdom) -> kinematic tree with merged fixed joints and an optional floating base.
#include "alma/model/model.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace alma::model {
namespace {

std::string BaseName(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

/// Collects console_bridge messages (urdfdom reports its parse errors through them).
class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

Eigen::Matrix3d ToRotation(const urdf::Rotation& r) {
  return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
}
Eigen::Vector3d ToVector(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

struct Placement {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

struct LumpedInertia {
  double mass = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();  // mass * com (body frame)
  Eigen::Matrix3d inertia_origin = Eigen::Matrix3d::Zero();  // about the body origin, body axes
  void Add(double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& I_c) {
    mass += m;
    first_moment += m * c;
    inertia_origin += I_c + m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  }
};

class Builder {
 public:
  Builder(const urdf::ModelInterface& urdf, const ModelOptions& options, std::string source)
      : urdf_(urdf), options_(options), source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& what) const { throw ModelError(source_ + ": " + what); }

  void CheckLinkInertial(const urdf::Link& link) const {
    if (!link.inertial) return;
    const auto& in = *link.inertial;
    if (!(in.mass > 0.0) || !std::isfinite(in.mass)) {
      std::ostringstream os;
      os << "link '" << link.name << "': mass must be positive (got " << in.mass << ")";
      Fail(os.str());
    }
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    if (!I.allFinite()) Fail("link '" + link.name + "': inertia has non-finite entries");
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
    // Semi-definite per link (real descriptions contain degenerate placeholder inertias on fixed links);
    // positive definite per moving body is checked after lumping.
    if (ev.minCoeff() < -1e-9 * std::max(1.0, ev.cwiseAbs().maxCoeff())) {
      std::ostringstream os;
      os << "link '" << link.name << "': inertia is not positive semi-definite (eigenvalues " << ev.transpose()
         << ")";
      Fail(os.str());
    }
  }

  // Lumped inertia contribution of a link given its placement in its body frame.
  void AddLink(const urdf::Link& link, const Placement& in_body, LumpedInertia& lumped) const {
    CheckLinkInertial(link);
    if (!link.inertial) return;
    const auto& in = *link.inertial;
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::Matrix3d R_li = ToRotation(in.origin.rotation);  // inertial frame in link frame
    const Eigen::Matrix3d R = in_body.R * R_li;
    const Eigen::Vector3d c = in_body.t + in_body.R * ToVector(in.origin.position);
    lumped.Add(in.mass, c, R * I * R.transpose());
  }

  // Rank of a child joint in the preferred order: its own, else the best rank in the subtree below it (so that
  // fixed joints in front of a listed joint, as in real descriptions, sort with it). INT_MAX when unlisted.
  int JointRank(const urdf::Joint& joint) const {
    const auto& order = options_.joint_order.empty() ? NotationJointOrder() : options_.joint_order;
    const auto it = std::find(order.begin(), order.end(), joint.name);
    if (it != order.end()) return static_cast<int>(it - order.begin());
    int best = std::numeric_limits<int>::max();
    if (const auto child = urdf_.getLink(joint.child_link_name)) {
      for (const auto& j : child->child_joints) best = std::min(best, JointRank(*j));
    }
    return best;
  }

  std::vector<urdf::JointSharedPtr> SortedChildJoints(const urdf::Link& link) const {
    std::vector<urdf::JointSharedPtr> joints = link.child_joints;
    std::sort(joints.begin(), joints.end(), [this](const urdf::JointSharedPtr& a, const urdf::JointSharedPtr& b) {
      const int ra = JointRank(*a), rb = JointRank(*b);
      return ra != rb ? ra < rb : a->name < b->name;
    });
    return joints;
  }

  // Visits `link` (belonging to body `body` at placement `in_body`), then its children depth-first.
  void Visit(const urdf::Link& link, int body, const Placement& in_body) {
    AddLink(link, in_body, lumped_[body]);
    Frame frame;
    frame.name = link.name;
    frame.body = body;
    frame.rotation = in_body.R;
    frame.translation = in_body.t;
    frames_.push_back(frame);
    for (const auto& joint : SortedChildJoints(link)) {
      const auto child = urdf_.getLink(joint->child_link_name);
      if (!child) Fail("joint '" + joint->name + "': child link '" + joint->child_link_name + "' not found");
      Placement joint_in_parent;
      joint_in_parent.R = ToRotation(joint->parent_to_joint_origin_transform.rotation);
      joint_in_parent.t = ToVector(joint->parent_to_joint_origin_transform.position);
      if (joint->type == urdf::Joint::FIXED) {
        Placement child_in_body;
        child_in_body.R = in_body.R * joint_in_parent.R;
        child_in_body.t = in_body.t + in_body.R * joint_in_parent.t;
        Visit(*child, body, child_in_body);
        continue;
      }
      Body b;
      switch (joint->type) {
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS:
          b.type = JointType::kRevolute;
          break;
        case urdf::Joint::PRISMATIC:
          b.type = JointType::kPrismatic;
          break;
        default: {
          static const std::map<int, std::string> kNames = {
              {urdf::Joint::FLOATING, "floating"}, {urdf::Joint::PLANAR, "planar"}, {urdf::Joint::UNKNOWN, "unknown"}};
          const auto it = kNames.find(joint->type);
          Fail("joint '" + joint->name + "': unsupported joint type '" + (it == kNames.end() ? "?" : it->second) +
               "' (supported: revolute, continuous, prismatic, fixed)");
        }
      }
      const Eigen::Vector3d axis = ToVector(joint->axis);
      if (!(axis.norm() > 1e-12)) Fail("joint '" + joint->name + "': axis is zero");
      b.axis = axis.normalized();
      b.name = child->name;
      b.joint_name = joint->name;
      b.parent = body;
      b.placement_rotation = in_body.R * joint_in_parent.R;
      b.placement_translation = in_body.t + in_body.R * joint_in_parent.t;
      const double inf = std::numeric_limits<double>::infinity();
      double lo = -inf, hi = inf, vel = inf, eff = inf;
      if (joint->limits) {
        if (joint->type != urdf::Joint::CONTINUOUS) {
          lo = joint->limits->lower;
          hi = joint->limits->upper;
          if (lo > hi) Fail("joint '" + joint->name + "': lower limit above upper limit");
        }
        if (joint->limits->velocity > 0) vel = joint->limits->velocity;
        if (joint->limits->effort > 0) eff = joint->limits->effort;
      }
      limits_.push_back({lo, hi, vel, eff});
      const int index = static_cast<int>(bodies_.size());
      bodies_.push_back(b);
      lumped_.emplace_back();
      Visit(*child, index, Placement{});
    }
  }

  struct Limits {
    double lo, hi, vel, eff;
  };

  const urdf::ModelInterface& urdf_;
  const ModelOptions& options_;
  std::string source_;
  std::vector<Body> bodies_;
  std::vector<LumpedInertia> lumped_;
  std::vector<Frame> frames_;
  std::vector<Limits> limits_;
};

}  // namespace

const std::vector<std::string>& NotationJointOrder() {
  static const std::vector<std::string> order = {
      "LF_HAA", "LF_HFE", "LF_KFE", "RF_HAA", "RF_HFE", "RF_KFE",
      "LH_HAA", "LH_HFE", "LH_KFE", "RH_HAA", "RH_HFE", "RH_KFE",
      "ARM_SH_ROT", "ARM_SH_FLE", "ARM_EL_FLE", "ARM_EL_ROT", "ARM_WR_FLE", "ARM_WR_ROT"};
  return order;
}

ModelOptions ModelOptions::AlmaC() {
  ModelOptions o;
  o.floating_base = true;
  o.joint_order = NotationJointOrder();
  return o;
}

Model Model::FromUrdfFile(const std::string& path, const ModelOptions& options) {
  std::ifstream file(path);
  if (!file) throw ModelError(path + ": cannot open URDF file");
  std::stringstream buffer;
  buffer << file.rdbuf();
  return FromUrdfString(buffer.str(), options, BaseName(path));
}

Model Model::FromUrdfString(const std::string& xml, const ModelOptions& options, const std::string& source_name) {
  CapturingHandler handler;
  console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr urdf;
  try {
    urdf = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    handler.messages += e.what();
  }
  console_bridge::useOutputHandler(previous);
  if (!urdf) {
    throw ModelError(source_name + ": malformed URDF" +
                     (handler.messages.empty() ? std::string() : ": " + handler.messages));
  }
  const auto root = urdf->getRoot();
  if (!root) throw ModelError(source_name + ": URDF has no root link");
  // Every link must be reachable from the root (urdfdom rejects several roots; this catches the rest).
  {
    std::vector<urdf::LinkSharedPtr> links;
    urdf->getLinks(links);
    for (const auto& l : links) {
      if (l != root && !l->getParent()) {
        throw ModelError(source_name + ": link '" + l->name + "' is not connected to the root link '" +
                         root->name + "'");
      }
    }
  }

  Builder builder(*urdf, options, source_name);
  Body root_body;
  root_body.name = root->name;
  builder.bodies_.push_back(root_body);
  builder.lumped_.emplace_back();
  builder.Visit(*root, 0, Placement{});

  Model m;
  m.name_ = urdf->getName();
  m.source_ = source_name;
  m.floating_base_ = options.floating_base;
  m.bodies_ = std::move(builder.bodies_);
  m.frames_ = std::move(builder.frames_);
  const int nb = static_cast<int>(m.bodies_.size());
  const int nj = nb - 1;
  const int nq_base = m.floating_base_ ? 7 : 0;
  const int nv_base = m.floating_base_ ? 6 : 0;
  m.nq_ = nq_base + nj;
  m.nv_ = nv_base + nj;
  m.lower_.resize(nj);
  m.upper_.resize(nj);
  m.velocity_limit_.resize(nj);
  m.effort_limit_.resize(nj);
  m.total_mass_ = 0.0;
  // Mass carried by each body's moving descendants (parents precede children in depth-first order).
  std::vector<double> descendant_mass(nb, 0.0);
  for (int i = nb - 1; i > 0; --i) {
    descendant_mass[m.bodies_[i].parent] += descendant_mass[i] + builder.lumped_[i].mass;
  }
  for (int i = 0; i < nb; ++i) {
    Body& b = m.bodies_[i];
    const LumpedInertia& li = builder.lumped_[i];
    const bool moving = i > 0 || m.floating_base_;
    if (i > 0) {
      b.idx_q = nq_base + i - 1;
      b.idx_v = nv_base + i - 1;
      m.joint_names_.push_back(b.joint_name);
      const auto& lim = builder.limits_[i - 1];
      m.lower_[i - 1] = lim.lo;
      m.upper_[i - 1] = lim.hi;
      m.velocity_limit_[i - 1] = lim.vel;
      m.effort_limit_[i - 1] = lim.eff;
    }
    b.mass = li.mass;
    if (li.mass > 0.0) {
      b.com = li.first_moment / li.mass;
      b.inertia = li.inertia_origin -
                  li.mass * (b.com.squaredNorm() * Eigen::Matrix3d::Identity() - b.com * b.com.transpose());
      b.inertia = 0.5 * (b.inertia + b.inertia.transpose()).eval();
    }
    m.total_mass_ += li.mass;
    if (!moving) continue;  // a fixed root's inertia does not matter
    // A massless intermediate body (e.g. between the two axes of a universal joint) is fine: what it moves
    // carries the inertia. A moving body with nothing to move is an error.
    if (!(li.mass > 0.0) && descendant_mass[i] > 0.0 && i > 0) continue;
    if (!(li.mass > 0.0)) {
      throw ModelError(source_name + ": link '" + b.name + "'" +
                       (b.joint_name.empty() ? std::string(" (the floating base)")
                                             : " (moved by joint '" + b.joint_name + "')") +
                       ": has no inertia (no <inertial> on it or on links fixed to it)");
    }
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(b.inertia).eigenvalues();
    // The lumped inertia of a moving body must be positive definite, as physics engines require.
    if (!(ev.minCoeff() > 1e-12 * std::max(1.0, ev.maxCoeff()))) {
      std::ostringstream os;
      os << source_name << ": link '" << b.name << "': inertia is not positive definite (eigenvalues "
         << ev.transpose() << (b.joint_name.empty() ? "" : ", lumped over the links fixed to it") << ")";
      throw ModelError(os.str());
    }
  }
  // Support paths and subtree ranges (depth-first order makes subtrees contiguous).
  m.support_.resize(nb);
  m.subtree_end_.assign(nb, 0);
  for (int i = 0; i < nb; ++i) {
    for (int k = i; k > 0; k = m.bodies_[k].parent) m.support_[i].push_back(k);
  }
  for (int i = nb - 1; i >= 0; --i) {
    int end = i + 1;
    for (int k = i + 1; k < nb; ++k) {
      int a = k;
      while (a > i) a = m.bodies_[a].parent;
      if (a != i) break;
      end = k + 1;
    }
    m.subtree_end_[i] = end;
  }
  // Check that each requested joint in joint_order exists (a typo there is a configuration error).
  for (const auto& name : options.joint_order) {
    if (std::find(m.joint_names_.begin(), m.joint_names_.end(), name) == m.joint_names_.end()) {
      throw ModelError(source_name + ": joint '" + name + "' from the joint order is not a movable joint of the URDF");
    }
  }
  return m;
}

bool Model::HasFrame(const std::string& name) const {
  return std::any_of(frames_.begin(), frames_.end(), [&](const Frame& f) { return f.name == name; });
}

int Model::FrameIndex(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(frames_.size()); ++i) {
    if (frames_[i].name == name) return i;
  }
  std::string known;
  for (const auto& f : frames_) known += (known.empty() ? "" : ", ") + f.name;
  throw ModelError(source_ + ": frame '" + name + "' not found; known frames: " + known);
}

int Model::JointIndex(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(joint_names_.size()); ++i) {
    if (joint_names_[i] == name) return i;
  }
  std::string known;
  for (const auto& j : joint_names_) known += (known.empty() ? "" : ", ") + j;
  throw ModelError(source_ + ": joint '" + name + "' not found; known joints: " + known);
}

Eigen::VectorXd Model::Neutral() const {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(nq_);
  if (floating_base_) q[6] = 1.0;
  for (int j = 0; j < nj(); ++j) {
    double x = 0.0;
    if (std::isfinite(lower_[j]) && x < lower_[j]) x = lower_[j];
    if (std::isfinite(upper_[j]) && x > upper_[j]) x = upper_[j];
    q[nq_ - nj() + j] = x;
  }
  return q;
}

std::vector<std::string> DefaultContactFrames(const Model& model) {
  auto ends_with = [](const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  // Feet first, then end-effectors, then elbows (the notation order for ALMA C), each group in frame order.
  std::vector<std::string> out;
  for (const char* suffix : {"_FOOT", "_EE", "_ELBOW"}) {
    for (const auto& f : model.frames()) {
      if (ends_with(f.name, suffix)) out.push_back(f.name);
    }
  }
  return out;
}

}  // namespace alma::model
