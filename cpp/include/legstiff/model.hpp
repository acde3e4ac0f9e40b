// The immutable description of a robot: a kinematic tree of rigid bodies, its joints and named frames.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "legstiff/spatial.hpp"

namespace legstiff {

enum class JointType {
  Fixed,      // root only: the root body is welded to the world (nq = nv = 0)
  Revolute,   // rotation about an axis of the joint frame (nq = nv = 1)
  Prismatic,  // translation along an axis of the joint frame (nq = nv = 1)
  Continuous, // unbounded rotation about an axis: q = [cos, sin] of the angle (nq = 2, nv = 1), as Pinocchio's
              // revolute-unbounded joint
  Planar,     // root only: q = [x, y, theta] in the world xy plane, v = dq/dt (world frame)
  FreeFlyer,  // root only: q = [p, quaternion x y z w], v = body-frame twist [v; w] (Pinocchio)
};

enum class FloatingBase { Fixed, Planar, Spatial };

const char* to_string(JointType t);

// Whether a joint moves something the dynamics see: mass below it, or rotational inertia below a revolute joint.
// Without either its column of M is zero and M is singular.
inline bool moves_inertia(JointType type, double subtree_mass, double subtree_rotational) {
  const bool rotates = type == JointType::Revolute || type == JointType::Continuous;
  return subtree_mass > 0.0 || (rotates && subtree_rotational > 0.0);
}

// The principal moments of a rotational inertia (about the centre of mass, kg m^2), ascending.
Vector3 principal_moments(const Matrix3& rotational);
// Whether ascending principal moments break the triangle inequality A + B >= C beyond round-off: no rigid body has
// them, and MuJoCo rejects such a body.
bool breaks_triangle_inequality(const Vector3& moments);
// The same test on a rotational inertia.
inline bool breaks_triangle_inequality(const Matrix3& rotational) {
  return breaks_triangle_inequality(principal_moments(rotational));
}

// Position limits apply to revolute and prismatic joints (a continuous joint has none); velocity and effort limits
// to every dof of the joint.
struct JointLimits {
  double lower = -std::numeric_limits<double>::infinity();     // position lower bound (rad or m)
  double upper = std::numeric_limits<double>::infinity();      // position upper bound (rad or m)
  double velocity = std::numeric_limits<double>::infinity();   // |dq/dt| bound (rad/s or m/s)
  double effort = std::numeric_limits<double>::infinity();     // |tau| bound (N m or N)
};

// One body and the joint that connects it to its parent.
struct Body {
  std::string name;                    // body (link) name
  std::string joint_name;              // name of the joint above this body
  int parent = -1;                     // parent body index; -1 is the world
  JointType joint_type = JointType::Fixed;
  Vector3 axis = Vector3::UnitZ();     // revolute, continuous or prismatic axis, in the joint frame
  int axis_coordinate = 2;             // k where the axis is +-e_k (0, 1, 2), else -1: the kinematics' fast turn
  SE3 placement;                       // joint frame in the parent body's frame at zero joint position
  Inertia inertia;                     // in the body's frame, fixed children merged in
  int idx_q = 0, idx_v = 0, nq = 0, nv = 0;
};

// A named operational frame rigidly attached to a body.
struct Frame {
  std::string name;
  int body = 0;
  SE3 placement;  // in the body's frame
};

// Coordinates of q that hold a unit vector: a FreeFlyer's quaternion (size 4), a continuous joint's (cos, sin)
// (size 2). Every check, normalisation and planner constraint on unit norm walks this one list.
enum class UnitNormKind { Quaternion, CosSin };
struct UnitNormBlock {
  int begin = 0;  // first index in q
  int size = 0;   // 4 or 2
  int body = 0;   // the body whose joint owns it
  UnitNormKind kind = UnitNormKind::Quaternion;  // the FreeFlyer's quaternion, or a continuous joint's (cos, sin)
};

class ModelBuilder;
class Model;

// Which model an object was built for: objects built on a model keep this and are checked against it.
struct ModelTag {
  std::string name;            // the model's name, for messages
  std::uint64_t signature = 0;  // hash of the tree, joints, inertias, limits and frames
  ModelTag() = default;
  explicit ModelTag(const Model& model);
  bool operator==(const ModelTag& o) const { return signature == o.signature && name == o.name; }
  bool operator!=(const ModelTag& o) const { return !(*this == o); }
};

// Throws Error when `what` (built for `tag`) is used with another model, naming both.
void check_same_model(const Model& model, const ModelTag& tag, const std::string& what);

class Model {
 public:
  int nq() const { return nq_; }
  int nv() const { return nv_; }
  // Number of actuated velocity coordinates: every dof but the floating base's.
  int na() const { return nv_ - root_nv(); }
  int root_nv() const { return bodies_.empty() ? 0 : bodies_[0].nv; }
  int root_nq() const { return bodies_.empty() ? 0 : bodies_[0].nq; }
  FloatingBase floating_base() const { return floating_base_; }
  int nbodies() const { return static_cast<int>(bodies_.size()); }
  const std::vector<Body>& bodies() const { return bodies_; }
  const std::vector<Frame>& frames() const { return frames_; }
  const Vector3& gravity() const { return gravity_; }
  const std::string& name() const { return name_; }
  // Equal for two models built from the same description; differs when anything that changes dynamics differs.
  std::uint64_t signature() const { return signature_; }

  // Throws std::invalid_argument naming the frame when it does not exist.
  int frame_id(const std::string& name) const;
  bool has_frame(const std::string& name) const;
  std::vector<std::string> frame_names() const;
  // The joints in the order of their coordinates in q and v, the floating base first
  // (a welded root has no coordinates and is not listed).
  std::vector<std::string> joint_names() const;
  // Names of the actuated joints, in the order of the columns of the selector B.
  std::vector<std::string> actuated_joint_names() const;

  // Per-coordinate limits; the floating base's and continuous joints' entries are unbounded.
  const VectorX& lower_position_limit() const { return lower_; }      // size nq
  const VectorX& upper_position_limit() const { return upper_; }      // size nq
  const VectorX& velocity_limit() const { return velocity_limit_; }   // size nv
  const VectorX& effort_limit() const { return effort_limit_; }       // size nv

  // The unit-norm blocks of q, in the order of q.
  const std::vector<UnitNormBlock>& unit_norm_blocks() const { return unit_norm_blocks_; }

  // Zero joint positions (a continuous joint at cos = 1, sin = 0), identity base orientation.
  VectorX neutral() const;
  // Total mass of the robot (kg).
  double total_mass() const { return total_mass_; }
  // What building it assumed that its description left open, one line each, for example a URDF effort limit
  // of 0 read as unbounded. Empty for a model that needed no assumption.
  const std::vector<std::string>& notes() const { return notes_; }
  // Whether every body stays in the world xy plane (detect_xy_planar): the dynamics then run 2-D passes.
  bool xy_planar() const { return xy_planar_; }

 private:
  friend class ModelBuilder;
  std::string name_;
  FloatingBase floating_base_ = FloatingBase::Fixed;
  int nq_ = 0, nv_ = 0;
  std::vector<Body> bodies_;
  std::vector<Frame> frames_;
  Vector3 gravity_ = Vector3(0.0, 0.0, -9.81);
  VectorX lower_, upper_, velocity_limit_, effort_limit_;
  double total_mass_ = 0.0;
  std::uint64_t signature_ = 0;
  std::vector<std::string> notes_;
  std::vector<UnitNormBlock> unit_norm_blocks_;
  bool xy_planar_ = false;
};

// One robot shared by everything built on it (Controller, Simulator, the references): it is immutable, so the
// objects can share it across threads, and it lives as long as the last of them.
using ModelPtr = std::shared_ptr<const Model>;
// `model`, or Error naming `who` when it is null.
const ModelPtr& require_model(const ModelPtr& model, const char* who);

// Assembles a Model body by body. Bodies must be added parent first.
class ModelBuilder {
 public:
  // The root body, attached to the world by the given floating base.
  ModelBuilder(const std::string& model_name, FloatingBase base, const std::string& root_body,
               const Inertia& root_inertia);

  // Adds a body below `parent` through a revolute, continuous or prismatic joint; returns its index. A continuous
  // joint's position limits must be unbounded.
  int add_joint(const std::string& joint_name, JointType type, const std::string& parent,
                const SE3& placement, const Vector3& axis, const std::string& body_name,
                const Inertia& inertia, const JointLimits& limits = JointLimits());
  // Welds a body to `parent`: its inertia merges into the parent and its name becomes a frame.
  void add_fixed_body(const std::string& parent, const SE3& placement, const std::string& body_name,
                      const Inertia& inertia);
  // Attaches a named frame to a body or to an existing frame.
  void add_frame(const std::string& name, const std::string& parent, const SE3& placement);
  void set_gravity(const Vector3& g);
  // Records an assumption the model is built on (Model::notes).
  void add_note(const std::string& note) { model_.notes_.push_back(note); }

  // Validates the tree (names, inertias, limits) and returns the model.
  Model build() const;

 private:
  const Frame& find_parent(const std::string& parent, const char* what) const;
  Model model_;
};

}  // namespace legstiff
