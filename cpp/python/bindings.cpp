// Thin pybind11 bindings: Python names equal the C++ names; arrays are numpy (float64).
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "legstiff/center_of_mass.hpp"
#include "legstiff/configuration.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/kinematics.hpp"
#include "legstiff/model.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/status.hpp"
#include "legstiff/urdf.hpp"

namespace py = pybind11;
using namespace legstiff;
using CRef = Eigen::Ref<const Eigen::VectorXd>;

namespace {

FloatingBase parse_base(const std::string& s) {
  if (s == "spatial") return FloatingBase::Spatial;
  if (s == "planar") return FloatingBase::Planar;
  if (s == "fixed") return FloatingBase::Fixed;
  throw Error("floating_base must be 'spatial', 'planar' or 'fixed', got '" + s + "'");
}

}  // namespace

void bind_all(py::module_& m);
void bind_contact(py::module_& m);
void bind_controller(py::module_& m);
void bind_planner(py::module_& m);

PYBIND11_MODULE(_core, m) {
  m.doc() = "legstiff: whole-body stiffness control of legged manipulators (compiled core).";
  m.attr("__version__") = LEGSTIFF_VERSION;
  py::register_exception<Error>(m, "Error", PyExc_ValueError);
  bind_all(m);
  bind_contact(m);
  bind_controller(m);
  bind_planner(m);
}

void bind_all(py::module_& m) {
  py::enum_<JointType>(m, "JointType")
      .value("Fixed", JointType::Fixed)
      .value("Revolute", JointType::Revolute)
      .value("Prismatic", JointType::Prismatic)
      .value("Continuous", JointType::Continuous)
      .value("Planar", JointType::Planar)
      .value("FreeFlyer", JointType::FreeFlyer);
  py::enum_<Status>(m, "Status")
      .value("OPTIMAL", Status::Optimal)
      .value("RELAXED", Status::Relaxed)
      .value("FAILED", Status::Failed)
      .value("INVALID_INPUT", Status::InvalidInput)
      .value("UNCONSTRAINED", Status::Unconstrained);
  py::enum_<FloatingBase>(m, "FloatingBase")
      .value("Fixed", FloatingBase::Fixed)
      .value("Planar", FloatingBase::Planar)
      .value("Spatial", FloatingBase::Spatial);
  py::enum_<ReferenceFrame>(m, "ReferenceFrame")
      .value("Local", ReferenceFrame::Local)
      .value("LocalWorldAligned", ReferenceFrame::LocalWorldAligned);

  py::class_<SE3>(m, "SE3", "Rigid placement: x_parent = R x_child + p.")
      .def(py::init<>())
      .def(py::init<const Matrix3&, const Vector3&>(), py::arg("R"), py::arg("p"))
      .def_readwrite("R", &SE3::R, "rotation, (3, 3)")
      .def_readwrite("p", &SE3::p, "translation, (3,), m")
      .def("__mul__", &SE3::operator*)
      .def("inverse", &SE3::inverse);
  py::class_<Inertia>(m, "Inertia", "Rigid-body inertia in the body frame.")
      .def(py::init<>())
      .def(py::init<double, const Vector3&, const Matrix3&>(), py::arg("mass"), py::arg("com"),
           py::arg("rotational"))
      .def_readwrite("mass", &Inertia::mass, "kg")
      .def_readwrite("com", &Inertia::com, "centre of mass, (3,), m")
      .def_readwrite("rotational", &Inertia::rotational, "inertia about the centre of mass, (3, 3), kg m^2");
  m.def(
      "breaks_triangle_inequality",
      [](const Matrix3& rotational) { return breaks_triangle_inequality(rotational); }, py::arg("rotational"),
        "Whether the principal moments of a (3, 3) inertia about the centre of mass (kg m^2) break A + B >= C "
        "beyond round-off: no rigid body has them, and MuJoCo rejects such a body (the rule of Model.notes).");
  py::class_<JointLimits>(m, "JointLimits")
      .def(py::init<>())
      .def_readwrite("lower", &JointLimits::lower, "position lower bound (rad or m)")
      .def_readwrite("upper", &JointLimits::upper, "position upper bound (rad or m)")
      .def_readwrite("velocity", &JointLimits::velocity, "|dq/dt| bound (rad/s or m/s)")
      .def_readwrite("effort", &JointLimits::effort, "|tau| bound (N m or N)");
  py::class_<Body>(m, "Body")
      .def_readonly("name", &Body::name)
      .def_readonly("joint_name", &Body::joint_name)
      .def_readonly("parent", &Body::parent)
      .def_readonly("joint_type", &Body::joint_type)
      .def_readonly("axis", &Body::axis)
      .def_readonly("axis_coordinate", &Body::axis_coordinate, "k where axis is +-e_k (0, 1, 2), else -1")
      .def_readonly("placement", &Body::placement)
      .def_readonly("inertia", &Body::inertia)
      .def_readonly("idx_q", &Body::idx_q)
      .def_readonly("idx_v", &Body::idx_v)
      .def_readonly("nq", &Body::nq)
      .def_readonly("nv", &Body::nv);
  py::class_<Frame>(m, "Frame")
      .def_readonly("name", &Frame::name)
      .def_readonly("body", &Frame::body)
      .def_readonly("placement", &Frame::placement);

  // Held by shared_ptr, so that the Controller, Simulator and references built on one Python Model share it.
  py::class_<Model, std::shared_ptr<Model>>(m, "Model",
                    "Immutable robot description, shared (not copied) by the Controller, Simulator and "
                    "references built on it. The convenience methods build a fresh Data per call; "
                    "use Data and the free functions in loops.")
      .def_static(
          "from_urdf",
          [](const std::string& path, const std::string& floating_base, const Vector3& gravity, bool repair,
             bool unbounded_zero_effort) {
            UrdfOptions o;
            o.repair = repair;
            o.unbounded_zero_effort = unbounded_zero_effort;
            return model_from_urdf(path, parse_base(floating_base), gravity, o);
          },
          py::arg("path"), py::arg("floating_base") = "spatial", py::arg("gravity") = Vector3(0.0, 0.0, -9.81),
          py::arg("repair") = false, py::arg("unbounded_zero_effort") = false,
          "Load a URDF. floating_base: 'spatial' (q = [p, quat xyzw, joints]), 'planar' ([x, y, theta, joints]) "
          "or 'fixed'. gravity: (3,), m/s^2. repair: lock massless moving subtrees and clamp negative principal "
          "moments down to -1e-6 kg m^2 to zero. unbounded_zero_effort: read a moving joint's effort=\"0\" as "
          "unbounded, where it is otherwise an error. Each change or assumption is listed in `notes`.")
      .def_static(
          "from_urdf_string",
          [](const std::string& xml, const std::string& floating_base, const Vector3& gravity, bool repair,
             bool unbounded_zero_effort) {
            UrdfOptions o;
            o.repair = repair;
            o.unbounded_zero_effort = unbounded_zero_effort;
            return model_from_urdf_string(xml, parse_base(floating_base), gravity, "<string>", o);
          },
          py::arg("xml"), py::arg("floating_base") = "spatial", py::arg("gravity") = Vector3(0.0, 0.0, -9.81),
          py::arg("repair") = false, py::arg("unbounded_zero_effort") = false, "As from_urdf, from the document's text.")
      .def_property_readonly("nq", &Model::nq, "configuration size")
      .def_property_readonly("nv", &Model::nv, "velocity size")
      .def_property_readonly("na", &Model::na, "number of actuated coordinates (nv minus the floating base)")
      .def_property_readonly("name", &Model::name)
      .def_property_readonly("signature", &Model::signature,
                             "hash of the description; objects built on this model remember it and are checked")
      .def_property_readonly("floating_base", &Model::floating_base)
      .def_property_readonly("gravity", &Model::gravity, "(3,), m/s^2")
      .def_property_readonly("total_mass", &Model::total_mass, "kg")
      .def_property_readonly("xy_planar", &Model::xy_planar,
                             "bool: every body stays in the world xy plane, so compute_all_terms runs 2-D passes")
      .def_property_readonly("bodies", &Model::bodies)
      .def_property_readonly("frames", &Model::frames)
      .def_property_readonly("lower_position_limit", &Model::lower_position_limit, "(nq,)")
      .def_property_readonly("upper_position_limit", &Model::upper_position_limit, "(nq,)")
      .def_property_readonly("velocity_limit", &Model::velocity_limit, "(nv,)")
      .def_property_readonly("effort_limit", &Model::effort_limit, "(nv,), N m or N; inf where unbounded")
      .def_property_readonly("notes", &Model::notes,
                             "list of str: what building the model assumed that its description left open")
      .def("frame_names", &Model::frame_names)
      .def("joint_names", &Model::joint_names, "joints in q/v order, the floating base ('root_joint') first")
      .def("actuated_joint_names", &Model::actuated_joint_names)
      .def("frame_id", &Model::frame_id, py::arg("name"))
      .def("has_frame", &Model::has_frame, py::arg("name"))
      .def("neutral", &Model::neutral, "(nq,)")
      .def(
          "mass_matrix", [](const Model& self, CRef q) { Data d(self); return MatrixX(crba(self, d, q)); },
          py::arg("q"), "M(q), (nv, nv)")
      .def(
          "nonlinear_effects",
          [](const Model& self, CRef q, CRef v) { Data d(self); return VectorX(nonlinear_effects(self, d, q, v)); },
          py::arg("q"), py::arg("v"), "h(q, v), (nv,)")
      .def(
          "gravity_torques", [](const Model& self, CRef q) { Data d(self); return VectorX(gravity_torques(self, d, q)); },
          py::arg("q"), "g(q), (nv,)")
      .def(
          "rnea", [](const Model& self, CRef q, CRef v, CRef a) { Data d(self); return VectorX(rnea(self, d, q, v, a)); },
          py::arg("q"), py::arg("v"), py::arg("a"), "M a + h, (nv,)")
      .def(
          "frame_placement",
          [](const Model& self, CRef q, const std::string& name) {
            Data d(self);
            return frame_placement(self, d, q, self.frame_id(name));
          },
          py::arg("q"), py::arg("name"))
      .def(
          "frame_position",
          [](const Model& self, CRef q, const std::string& name) {
            Data d(self);
            return Vector3(frame_placement(self, d, q, self.frame_id(name)).p);
          },
          py::arg("q"), py::arg("name"), "world position, (3,), m")
      .def(
          "frame_jacobian",
          [](const Model& self, CRef q, const std::string& name) {
            Data d(self);
            return Matrix3X(frame_jacobian(self, d, q, self.frame_id(name)).topRows<3>());
          },
          py::arg("q"), py::arg("name"), "world-aligned translational Jacobian, (3, nv)")
      .def(
          "frame_jacobian_6d",
          [](const Model& self, CRef q, const std::string& name, ReferenceFrame ref) {
            Data d(self);
            return Matrix6X(frame_jacobian(self, d, q, self.frame_id(name), ref));
          },
          py::arg("q"), py::arg("name"), py::arg("ref") = ReferenceFrame::LocalWorldAligned,
          "6-D Jacobian [linear; angular], (6, nv)")
      .def(
          "frame_bias_acceleration",
          [](const Model& self, CRef q, CRef v, const std::string& name) {
            Data d(self);
            return Vector3(frame_bias_acceleration(self, d, q, v, self.frame_id(name)).head<3>());
          },
          py::arg("q"), py::arg("v"), py::arg("name"), "dJ/dt v of the frame origin, world-aligned, (3,), m/s^2")
      .def(
          "frame_bias_acceleration_6d",
          [](const Model& self, CRef q, CRef v, const std::string& name, ReferenceFrame ref) {
            Data d(self);
            return Vector6(frame_bias_acceleration(self, d, q, v, self.frame_id(name), ref));
          },
          py::arg("q"), py::arg("v"), py::arg("name"), py::arg("ref") = ReferenceFrame::LocalWorldAligned,
          "[linear; angular] bias acceleration, (6,)")
      .def(
          "center_of_mass", [](const Model& self, CRef q) { Data d(self); return Vector3(center_of_mass(self, d, q)); },
          py::arg("q"), "(3,), m")
      .def(
          "com_jacobian", [](const Model& self, CRef q) { Data d(self); return Matrix3X(com_jacobian(self, d, q)); },
          py::arg("q"), "(3, nv)")
      .def(
          "integrate",
          [](const Model& self, CRef q, CRef v) {
            VectorX out(self.nq());
            integrate(self, q, v, out);
            return out;
          },
          py::arg("q"), py::arg("v"), "q (+) v, (nq,)")
      .def(
          "integrate_joints",
          [](const Model& self, CRef q, CRef dq_joints) {
            VectorX out(self.nq());
            integrate_joints(self, q, dq_joints, out);
            return out;
          },
          py::arg("q"), py::arg("dq_joints"),
          "q (nq,) with only the joints below the root moved by dq_joints (na,), rad or m, each on its manifold; "
          "the floating base is copied. (nq,)")
      .def(
          "difference",
          [](const Model& self, CRef q0, CRef q1) {
            VectorX out(self.nv());
            difference(self, q0, q1, out);
            return out;
          },
          py::arg("q0"), py::arg("q1"), "q1 (-) q0, (nv,)")
      .def(
          "check_configuration",
          [](const Model& self, CRef q, const std::string& name) { check_configuration(self, q, name.c_str()); },
          py::arg("q"), py::arg("name") = "q",
          "Raises ValueError naming `name` when q (nq,) has the wrong size, a non-finite entry, or a base quaternion "
          "or continuous joint's (cos, sin) off unit norm by more than 1e-6")
      .def(
          "normalize",
          [](const Model& self, CRef q) {
            VectorX out = q;
            normalize(self, out);
            return out;
          },
          py::arg("q"), "q with the base quaternion and each continuous joint's (cos, sin) scaled to unit norm, (nq,)");

  py::class_<ModelBuilder>(m, "ModelBuilder", "Assembles a Model body by body, parents first.")
      .def(py::init<const std::string&, FloatingBase, const std::string&, const Inertia&>(), py::arg("name"),
           py::arg("floating_base"), py::arg("root_body"), py::arg("root_inertia"))
      .def("add_joint", &ModelBuilder::add_joint, py::arg("joint_name"), py::arg("type"), py::arg("parent"),
           py::arg("placement"), py::arg("axis"), py::arg("body_name"), py::arg("inertia"),
           py::arg("limits") = JointLimits())
      .def("add_fixed_body", &ModelBuilder::add_fixed_body, py::arg("parent"), py::arg("placement"),
           py::arg("body_name"), py::arg("inertia"))
      .def("add_frame", &ModelBuilder::add_frame, py::arg("name"), py::arg("parent"), py::arg("placement"))
      .def("set_gravity", &ModelBuilder::set_gravity, py::arg("gravity"))
      .def("build", &ModelBuilder::build);

  py::class_<Data>(m, "Data", "Preallocated workspaces for one Model.")
      .def(py::init<const Model&>(), py::arg("model"))
      .def_readonly("M", &Data::M)
      .def_readonly("nle", &Data::nle)
      .def_readonly("g", &Data::g)
      .def_readonly("tau", &Data::tau)
      .def_readonly("J", &Data::J)
      .def_readonly("com", &Data::com)
      .def_readonly("Jcom", &Data::Jcom)
      .def_readonly("oMi", &Data::oMi);

  m.def("compute_all_terms", &compute_all_terms, py::arg("model"), py::arg("data"), py::arg("q"), py::arg("v"),
        "Placements, Jacobians, M, h and the centre of mass in one pass.");
  m.def("crba", &crba, py::arg("model"), py::arg("data"), py::arg("q"), py::return_value_policy::copy);
  m.def("rnea", &rnea, py::arg("model"), py::arg("data"), py::arg("q"), py::arg("v"), py::arg("a"),
        py::return_value_policy::copy);
  m.def("nonlinear_effects", &nonlinear_effects, py::arg("model"), py::arg("data"), py::arg("q"), py::arg("v"),
        py::return_value_policy::copy);
  m.def("gravity_torques", &gravity_torques, py::arg("model"), py::arg("data"), py::arg("q"),
        py::return_value_policy::copy);
  m.def("paper_quadruped", []() { return paper_quadruped(); },
        "The paper's planar quadruped with a 2-link arm (docs/paper_example.md); frames E, F, D.");
  m.def("paper_quadruped_q0", []() { return paper_quadruped_q0(); }, "docs/paper_example.md's corrected q0, (9,)");
}
