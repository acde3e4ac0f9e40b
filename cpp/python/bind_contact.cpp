// Bindings of the stance, the compliant plane, the constrained dynamics and the simulator.
#include <exception>

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/simulator.hpp"

namespace py = pybind11;
using namespace legstiff;

namespace {

Vector3 as_vector3(const Eigen::VectorXd& x, const char* what) {
  if (x.size() == 2) return Vector3(x[0], x[1], 0.0);
  if (x.size() == 3) return Vector3(x[0], x[1], x[2]);
  throw Error(std::string(what) + " must have 2 (planar) or 3 entries, got " + std::to_string(x.size()));
}

// An omitted (empty) normal means the model's default up, which Stance encodes as zero.
Vector3 optional_normal(const Eigen::VectorXd& x) { return x.size() == 0 ? Vector3(Vector3::Zero()) : as_vector3(x, "normal"); }

// Wraps a Python callable f(t, q, v) -> tau or (tau, Status) as a TorqueController.
class PyCallbackController : public TorqueController {
 public:
  explicit PyCallbackController(py::function f) : f_(std::move(f)) {}
  Status compute(double t, const VectorX& q, const VectorX& v, VectorX& tau) noexcept override {
    try {
      py::object r = f_(t, q, v);
      Status status = Status::Optimal;
      if (py::isinstance<py::tuple>(r)) {
        py::tuple tup = r;
        status = tup[1].cast<Status>();
        r = tup[0];
      }
      const VectorX out = r.cast<VectorX>();
      if (out.size() != tau.size()) throw Error("controller returned " + std::to_string(out.size()) +
                                                " torques, expected " + std::to_string(tau.size()));
      tau = out;
      return status;
    } catch (...) {
      error_ = std::current_exception();
      tau.setConstant(std::numeric_limits<double>::quiet_NaN());
      return Status::Failed;
    }
  }
  void rethrow() {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  py::function f_;
  std::exception_ptr error_;
};

std::vector<Foot> feet_from_python(const py::list& feet) {
  std::vector<Foot> out;
  for (const auto& item : feet) out.push_back(item.cast<Foot>());
  return out;
}

}  // namespace

// The free functions index into every part by the model's frames and sizes: all must be built on that model.
void check_parts(const Model& model, const Data& data, const Stance& stance, const CompliantPlane* plane,
                 const ContactData& cd) {
  check_same_model(model, data.model_tag, "data");
  check_same_model(model, stance.model_tag(), "the stance");
  if (plane) check_same_model(model, plane->model_tag(), "the compliant plane");
  check_same_model(model, cd.model_tag, "the contact data");
  if (cd.A.rows() != stance.rows())
    throw Error("the contact data was built for a stance of " + std::to_string(cd.A.rows() / stance.dim()) +
                " feet, not for this one of " + std::to_string(stance.size()));
}

void bind_contact(py::module_& m) {
  py::class_<Foot>(m, "Foot", "A point foot held at a fixed world point.")
      .def(py::init([](const std::string& frame, const Eigen::VectorXd& anchor, const Eigen::VectorXd& normal,
                       double friction_coefficient) {
             Foot f;
             f.frame = frame;
             f.anchor = as_vector3(anchor, "anchor");
             f.normal = optional_normal(normal);
             f.friction_coefficient = friction_coefficient;
             return f;
           }),
           py::arg("frame"), py::arg("anchor"), py::arg("normal") = Eigen::VectorXd(),
           py::arg("friction_coefficient") = 0.5,
           "frame: foot frame name; anchor: (2,) or (3,) world point, m; normal: ground normal (normalised; "
           "default up); friction_coefficient: mu, for the simulator's slip flags")
      .def_readwrite("frame", &Foot::frame)
      .def_readwrite("anchor", &Foot::anchor)
      .def_readwrite("normal", &Foot::normal)
      .def_readwrite("friction_coefficient", &Foot::friction_coefficient, "mu (dimensionless)")
      .def_readwrite("friction", &Foot::friction_coefficient, "alias of friction_coefficient (its earlier name)");
  py::class_<StanceFoot>(m, "StanceFoot")
      .def_readonly("frame_name", &StanceFoot::frame_name)
      .def_readonly("frame", &StanceFoot::frame)
      .def_readonly("anchor", &StanceFoot::anchor)
      .def_readonly("normal", &StanceFoot::normal)
      .def_readonly("tangents", &StanceFoot::tangents)
      .def_readonly("friction_coefficient", &StanceFoot::friction_coefficient, "mu (dimensionless)")
      .def_readonly("friction", &StanceFoot::friction_coefficient, "alias of friction_coefficient");
  py::class_<Stance>(m, "Stance", "Point feet at fixed world points, each with its own ground normal.")
      .def(py::init([](const Model& model, const py::list& feet) { return Stance(model, feet_from_python(feet)); }),
           py::arg("model"), py::arg("feet"))
      .def_static(
          "at_configuration",
          [](const Model& model, const VectorX& q, const std::vector<std::string>& frames,
             const Eigen::VectorXd& normal, double friction_coefficient) {
            return Stance::at_configuration(model, q, frames, optional_normal(normal), friction_coefficient);
          },
          py::arg("model"), py::arg("q"), py::arg("frames"), py::arg("normal") = Eigen::VectorXd(),
          py::arg("friction_coefficient") = 0.5, "Feet anchored where the frames are at q; mu for every foot.")
      .def_property_readonly("size", &Stance::size, "number of feet")
      .def_property_readonly("dim", &Stance::dim, "2 (planar) or 3")
      .def_property_readonly("rows", &Stance::rows, "dim * size")
      .def_property_readonly("feet", &Stance::feet)
      .def_property_readonly("model_name", [](const Stance& s) { return s.model_tag().name; },
                             "the model the stance was built for")
      .def("frame_names", [](const Stance& s) {
        std::vector<std::string> out;
        for (const auto& f : s.feet()) out.push_back(f.frame_name);
        return out;
      });

  py::class_<CompliantPlane>(m, "CompliantPlane", "A plane of stiffness k that the end-effector frame presses into.")
      .def(py::init([](const Model& model, const std::string& frame, const Eigen::VectorXd& point,
                       const Eigen::VectorXd& normal, double stiffness) {
             return CompliantPlane(model, frame, as_vector3(point, "point"), as_vector3(normal, "normal"), stiffness);
           }),
           py::arg("model"), py::arg("frame"), py::arg("point"), py::arg("normal"), py::arg("stiffness"),
           "frame: end-effector D; point: r_D* on the plane, m; normal: out of the environment (normalised); "
           "stiffness: N/m")
      .def("penetration", &CompliantPlane::penetration, py::arg("r"), "n^T (r - r*), m; negative inside")
      .def("force", &CompliantPlane::force, py::arg("r"), "force on the plane, N")
      .def_property_readonly("frame", &CompliantPlane::frame)
      .def_property_readonly("frame_name", &CompliantPlane::frame_name)
      .def_property_readonly("point", &CompliantPlane::point)
      .def_property_readonly("normal", &CompliantPlane::normal)
      .def_property_readonly("stiffness", &CompliantPlane::stiffness)
      .def_property_readonly("model_name", [](const CompliantPlane& p) { return p.model_tag().name; },
                             "the model the plane was built for");

  py::class_<Baumgarte>(m, "Baumgarte", "Closure stabilisation c'' + kd c' + kp c = 0.")
      .def(py::init([](bool enabled, double kp, double kd) { return Baumgarte{enabled, kp, kd}; }),
           py::arg("enabled") = true, py::arg("kp") = Baumgarte().kp, py::arg("kd") = Baumgarte().kd)
      .def_readwrite("enabled", &Baumgarte::enabled)
      .def_readwrite("kp", &Baumgarte::kp, "1/s^2")
      .def_readwrite("kd", &Baumgarte::kd, "1/s");

  py::class_<ContactData>(m, "ContactData", "Workspaces of the constrained dynamics.")
      .def(py::init<const Model&, const Stance&>(), py::arg("model"), py::arg("stance"))
      .def_readonly("A", &ContactData::A, "contact Jacobian, (d*s, nv)")
      .def_readonly("contact_bias_acceleration", &ContactData::contact_bias_acceleration,
                    "dA/dt v, the feet's acceleration at zero qdd, (d*s,), m/s^2")
      .def_readonly("closure_residual", &ContactData::closure_residual, "c1: foot positions - anchors, (d*s,), m")
      .def_readonly("bias_with_plane", &ContactData::bias_with_plane, "h_k: h plus the plane's force, eq. (12), (nv,)")
      .def_readonly("J_D", &ContactData::J_D, "(3, nv)")
      .def_readonly("r_D", &ContactData::r_D, "(3,), m")
      .def_readonly("penetration", &ContactData::penetration, "m")
      .def_readonly("plane_force", &ContactData::plane_force, "N")
      .def_readonly("force_from_torque", &ContactData::force_from_torque, "B1 of lambda = B1 tau + B2, (d*s, na)")
      .def_readonly("force_bias", &ContactData::force_bias, "B2 of eq. (15), (d*s,), N")
      // The paper's symbols, kept for scripts written against them.
      .def_readonly("dA_v", &ContactData::contact_bias_acceleration, "alias of contact_bias_acceleration")
      .def_readonly("c1", &ContactData::closure_residual, "alias of closure_residual")
      .def_readonly("h_k", &ContactData::bias_with_plane, "alias of bias_with_plane")
      .def_readonly("B1", &ContactData::force_from_torque, "alias of force_from_torque")
      .def_readonly("B2", &ContactData::force_bias, "alias of force_bias")
      .def_readonly("normal_map", &ContactData::normal_map, "(s, na)")
      .def_readonly("normal_offset", &ContactData::normal_offset, "(s,), N")
      .def_readonly("tangent_map", &ContactData::tangent_map, "((d-1)*s, na)")
      .def_readonly("tangent_offset", &ContactData::tangent_offset, "((d-1)*s,), N")
      .def_readonly("lambda_", &ContactData::lambda, "foot reactions, world frame, (d*s,), N")
      .def_readonly("ddq", &ContactData::ddq, "(nv,)")
      .def_readonly("normal_force", &ContactData::normal_force, "N: normal force per foot, (s,), N")
      .def_readonly("tangential_force", &ContactData::tangential_force,
                    "f: tangential force per foot, (d-1) each, ((d-1)*s,), N")
      .def_readonly("N", &ContactData::normal_force, "alias of normal_force")
      .def_readonly("f", &ContactData::tangential_force, "alias of tangential_force");

  m.def(
      "compute_constraint_terms",
      [](const Model& model, Data& data, const Stance& stance, const CompliantPlane* plane, ContactData& cd,
         const VectorX& q, const VectorX& v) {
        check_parts(model, data, stance, plane, cd);
        compute_all_terms(model, data, q, v);
        compute_constraint_terms(model, data, stance, plane, cd);
      },
      py::arg("model"), py::arg("data"), py::arg("stance"), py::arg("plane"), py::arg("cd"), py::arg("q"),
      py::arg("v"), "compute_all_terms, then A, contact_bias_acceleration, closure_residual, bias_with_plane and the plane "
                   "terms into cd (plane may be None).");
  m.def(
      "compute_contact_maps",
      [](const Model& model, Data& data, const Stance& stance, const CompliantPlane* plane, ContactData& cd,
         const VectorX& q, const VectorX& v) {
        check_parts(model, data, stance, plane, cd);
        compute_all_terms(model, data, q, v);
        compute_constraint_terms(model, data, stance, plane, cd);
        if (!compute_contact_maps(model, data, stance, cd)) throw Error("singular constraint: A M^-1 A^T");
      },
      py::arg("model"), py::arg("data"), py::arg("stance"), py::arg("plane"), py::arg("cd"), py::arg("q"),
      py::arg("v"), "Also force_from_torque and force_bias (B1, B2 of eq. 15) and the per-foot maps N = normal_map tau + "
                   "normal_offset (eq. 25).");
  m.def(
      "forward_dynamics",
      [](const Model& model, Data& data, const Stance& stance, const CompliantPlane* plane, ContactData& cd,
         const VectorX& q, const VectorX& v, const VectorX& tau, const Baumgarte& b) {
        check_parts(model, data, stance, plane, cd);
        if (!forward_dynamics(model, data, stance, plane, cd, q, v, tau, b)) throw Error("singular constraint");
        return VectorX(cd.ddq);
      },
      py::arg("model"), py::arg("data"), py::arg("stance"), py::arg("plane"), py::arg("cd"), py::arg("q"),
      py::arg("v"), py::arg("tau"), py::arg("baumgarte") = Baumgarte(),
      "KKT forward dynamics of (13); returns qdd (nv,), and fills cd.lambda_, cd.normal_force, cd.tangential_force.");

  py::enum_<SimulationStatus>(m, "SimulationStatus")
      .value("COMPLETED", SimulationStatus::Completed)
      .value("DIVERGED", SimulationStatus::Diverged)
      .value("SINGULAR", SimulationStatus::Singular)
      .value("CONTROLLER_NON_FINITE", SimulationStatus::ControllerNonFinite)
      .value("CONTACT_LOST", SimulationStatus::ContactLost);
  py::class_<SimulationSettings>(m, "SimulationSettings")
      .def(py::init([](double duration, double time_step, double control_rate, const Baumgarte& b) {
             return SimulationSettings{duration, time_step, control_rate, b};
           }),
           py::arg("duration") = SimulationSettings().duration, py::arg("time_step") = SimulationSettings().time_step,
           py::arg("control_rate") = SimulationSettings().control_rate, py::arg("baumgarte") = Baumgarte())
      .def_readwrite("duration", &SimulationSettings::duration, "s")
      .def_readwrite("time_step", &SimulationSettings::time_step, "RK4 step, s")
      .def_readwrite("control_rate", &SimulationSettings::control_rate, "Hz")
      .def_readwrite("baumgarte", &SimulationSettings::baumgarte)
      .def_readwrite("stop_on_contact_loss", &SimulationSettings::stop_on_contact_loss,
                     "end with CONTACT_LOST once a foot pulls (N < 0) or slips (|f| > mu N)");

#define LOG_FIELD(name, doc) \
  .def_property_readonly(#name, [](const SimulationLog& L) { return L.name.topRows(L.samples).eval(); }, doc)
  py::class_<SimulationLog>(m, "SimulationLog", "Per control sample records; rows = samples.")
      LOG_FIELD(t, "(K,), s")
      LOG_FIELD(q, "(K, nq)")
      LOG_FIELD(v, "(K, nv)")
      LOG_FIELD(tau, "(K, na), N m")
      LOG_FIELD(lambda, "(K, d*s), N, world frame")
      LOG_FIELD(normal_force, "(K, s), N")
      LOG_FIELD(tangential_force, "(K, (d-1)*s), N")
      LOG_FIELD(friction_ratio, "(K, s): f/N (planar, signed) or |f|/N")
      LOG_FIELD(end_effector, "(K, 3), m")
      LOG_FIELD(penetration, "(K,), m")
      LOG_FIELD(plane_force, "(K,), N")
      LOG_FIELD(closure_residual, "(K,), max |c1|, m")
      LOG_FIELD(controller_status, "(K,) controller Status codes (int(Status.X)); controller_statuses names them")
      .def_property_readonly(
          "controller_statuses",
          [](const SimulationLog& L) {
            std::vector<Status> out;
            for (int k = 0; k < L.samples; ++k) out.push_back(static_cast<Status>(L.controller_status[k]));
            return out;
          },
          "list of K Status values, one per control sample")
      LOG_FIELD(controller_time, "(K,) wall time of each controller call, s")
      LOG_FIELD(lift_off, "(K, s) 1 where N < 0")
      LOG_FIELD(slip, "(K, s) 1 where |f| > mu N")
      LOG_FIELD(min_normal_force_step, "(K, s) min N over every RK4 step from t_k to t_k+1, N")
      LOG_FIELD(max_friction_ratio_step, "(K, s) max |f|/N over every RK4 step from t_k to t_k+1")
      .def_readonly("samples", &SimulationLog::samples)
      .def_readonly("status", &SimulationLog::status)
      .def_readonly("stop_time", &SimulationLog::stop_time, "s")
      .def_readonly("steps", &SimulationLog::steps, "RK4 steps taken");
#undef LOG_FIELD

  py::class_<TorqueController>(m, "TorqueController", "Base of the C++ controllers the simulator can sample.");

  py::class_<Simulator>(m, "Simulator", "RK4 simulation of the stance-constrained dynamics.")
      .def(py::init([](std::shared_ptr<Model> model, const Stance& stance, const CompliantPlane* plane,
                       const SimulationSettings& s) {
             return Simulator(ModelPtr(std::move(model)), stance,
                              plane ? std::optional<CompliantPlane>(*plane) : std::nullopt, s);
           }),
           py::arg("model"), py::arg("stance"), py::arg("plane") = nullptr,
           py::arg("settings") = SimulationSettings())
      .def(
          "run",
          [](Simulator& sim, const VectorX& q0, const VectorX& v0, py::object controller,
             py::object progress) -> const SimulationLog& {
            std::function<void(double)> report;
            if (!progress.is_none()) {
              report = [progress](double fraction) {
                py::gil_scoped_acquire gil;
                progress(fraction);
              };
            }
            if (py::isinstance<TorqueController>(controller)) {
              TorqueController& c = controller.cast<TorqueController&>();
              py::gil_scoped_release release;
              return sim.run(q0, v0, c, report);
            }
            if (!PyCallable_Check(controller.ptr()))
              throw Error("controller must be a legstiff controller or a callable f(t, q, v) -> tau");
            PyCallbackController c(controller.cast<py::function>());
            const SimulationLog& log = sim.run(q0, v0, c, report);
            c.rethrow();
            return log;
          },
          py::arg("q0"), py::arg("v0"), py::arg("controller"), py::arg("progress") = py::none(),
          py::return_value_policy::reference_internal,
          "Simulate from (q0, v0). controller: a C++ controller (no Python in the loop) or f(t, q, v) -> tau "
          "or (tau, Status). progress: optional f(fraction) called about every 1% of the run.")
      .def_property_readonly("log", &Simulator::log, py::return_value_policy::reference_internal)
      .def("reset", &Simulator::reset, py::arg("q0"), py::arg("v0"), "Sets the state for stepping by hand.")
      .def("advance", &Simulator::advance, py::arg("tau"),
           "Holds tau (na,) for one control period of RK4 steps; returns the SimulationStatus (no log).")
      .def_property_readonly("q", [](const Simulator& s) { return VectorX(s.q()); }, "(nq,)")
      .def_property_readonly("v", [](const Simulator& s) { return VectorX(s.v()); }, "(nv,)")
      .def_property_readonly("substeps", &Simulator::substeps);
}
