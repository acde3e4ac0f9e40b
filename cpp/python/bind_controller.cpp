// Bindings of the trajectories, the QP interface and the per-loop controller.
#include <optional>
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "legstiff/controller.hpp"
#include "legstiff/error.hpp"
#include "legstiff/path_check.hpp"
#include "legstiff/status_watchdog.hpp"
#include "legstiff/task_space_reference.hpp"

namespace py = pybind11;
using namespace legstiff;

void bind_controller(py::module_& m) {
  py::enum_<TrajectoryKind>(m, "TrajectoryKind")
      .value("Quartic", TrajectoryKind::Quartic)
      .value("Quintic", TrajectoryKind::Quintic);
  py::class_<Reference, std::shared_ptr<Reference>>(m, "Reference", "A desired (q, v, a) over time.")
      .def(
          "sample",
          [](const Reference& r, double t, const Model* model) {
            if (model) check_same_model(*model, r.model_tag(), "this reference");
            if (!std::isfinite(t)) throw Error("t must be finite, got " + std::to_string(t));
            VectorX q(r.nq()), v(r.nv()), a(r.nv());
            r.sample(t, q, v, a);
            return py::make_tuple(q, v, a);
          },
          py::arg("t"), py::arg("model") = nullptr,
          "(q (nq,), v (nv,), a (nv,)) at time t (s); `model`, if given, must be the one it was built for")
      .def_property_readonly("model_name", [](const Reference& r) { return r.model_tag().name; });
  py::class_<PolynomialTrajectory, Reference, std::shared_ptr<PolynomialTrajectory>>(
      m, "PolynomialTrajectory", "q0 (+) s(t/T) (q_f (-) q0): quartic (the paper's) or quintic, held after T.")
      .def(py::init([](std::shared_ptr<Model> model, const VectorX& q0, const VectorX& qf, double duration,
                       TrajectoryKind kind) {
             return std::make_shared<PolynomialTrajectory>(ModelPtr(std::move(model)), q0, qf, duration, kind);
           }),
           py::arg("model"),
           py::arg("q0"), py::arg("q_f"), py::arg("duration"), py::arg("kind") = TrajectoryKind::Quartic)
      .def_property_readonly("duration", &PolynomialTrajectory::duration, "s")
      .def_property_readonly("kind", &PolynomialTrajectory::kind)
      .def_property_readonly("start", &PolynomialTrajectory::start)
      .def_property_readonly("end", &PolynomialTrajectory::end)
      .def_static(
          "profile",
          [](TrajectoryKind k, double x) {
            double s, ds, dds;
            PolynomialTrajectory::profile(k, x, s, ds, dds);
            return py::make_tuple(s, ds, dds);
          },
          py::arg("kind"), py::arg("x"), "(s, ds/dx, d2s/dx2) of the normalised profile at x in [0, 1]");
  py::class_<TimeShiftedReference, Reference, std::shared_ptr<TimeShiftedReference>>(
      m, "TimeShiftedReference",
      "`reference` started at start_time (s): sample(t) is reference.sample(t - start_time). For a reference handed "
      "to a running loop, whose clock is past the reference's own t = 0.")
      .def(py::init([](std::shared_ptr<Reference> reference, double start_time) {
             return std::make_shared<TimeShiftedReference>(std::move(reference), start_time);
           }),
           py::arg("reference"), py::arg("start_time"))
      .def_property_readonly("start_time", &TimeShiftedReference::start_time, "s")
      .def_property_readonly(
          "reference", [](const TimeShiftedReference& r) { return std::const_pointer_cast<Reference>(r.reference()); },
          "the wrapped reference");
  py::class_<ConstantReference, Reference, std::shared_ptr<ConstantReference>>(m, "ConstantReference")
      .def(py::init<const Model&, const VectorX&>(), py::arg("model"), py::arg("q"), "Holds q (nq,) at rest.");

  py::class_<TaskSpaceReferenceSettings>(m, "TaskSpaceReferenceSettings", "See task_space_reference.hpp.")
      .def(py::init<>())
      .def_readwrite("duration", &TaskSpaceReferenceSettings::duration, "T, s")
      .def_readwrite("press_end", &TaskSpaceReferenceSettings::press_end,
                     "fraction of T at which the press reaches full depth")
      .def_readwrite("slide_start", &TaskSpaceReferenceSettings::slide_start,
                     "fraction of T at which the slide starts (it ends at T)")
      .def_readwrite("time_step", &TaskSpaceReferenceSettings::time_step, "integration and storage step, s")
      .def_readwrite("task_kp", &TaskSpaceReferenceSettings::task_kp, "end-effector path feedback, 1/s^2")
      .def_readwrite("task_kd", &TaskSpaceReferenceSettings::task_kd, "1/s")
      .def_readwrite("posture_kp", &TaskSpaceReferenceSettings::posture_kp, "posture feedback, 1/s^2")
      .def_readwrite("posture_kd", &TaskSpaceReferenceSettings::posture_kd, "1/s");
  py::class_<TaskSpaceReference, Reference, std::shared_ptr<TaskSpaceReference>>(
      m, "TaskSpaceReference",
      "A reference on the stance manifold: feet on their anchors at every instant, the end-effector on a "
      "press-then-slide Cartesian path that never presses past the target, the redundancy toward q_f.")
      .def(py::init([](std::shared_ptr<Model> model, const Stance& stance, const std::string& ee, const VectorX& q0,
                       const VectorX& q_f, const Eigen::VectorXd& target, const Eigen::VectorXd& normal,
                       const TaskSpaceReferenceSettings& s) {
             if (target.size() != 3 || normal.size() != 3) throw Error("target and normal must have 3 entries");
             return std::make_shared<TaskSpaceReference>(ModelPtr(std::move(model)), stance, ee, q0, q_f,
                                                         Vector3(target), Vector3(normal), s);
           }),
           py::arg("model"), py::arg("stance"), py::arg("end_effector"), py::arg("q0"), py::arg("q_f"),
           py::arg("target"), py::arg("normal"), py::arg("settings") = TaskSpaceReferenceSettings(),
           "target: r_Df (3,), m; normal: the plane's outward normal (3,); q0 (nq,) on the stance; q_f (nq,) planned")
      .def_property_readonly("duration", &TaskSpaceReference::duration, "s")
      .def_property_readonly("samples", &TaskSpaceReference::samples)
      .def_property_readonly("time_step", &TaskSpaceReference::time_step, "s")
      .def_property_readonly("max_foot_drift", &TaskSpaceReference::max_foot_drift, "m, over the stored samples")
      .def_property_readonly("max_closure_velocity", &TaskSpaceReference::max_closure_velocity, "|A v|, m/s")
      .def_property_readonly("max_closure_acceleration", &TaskSpaceReference::max_closure_acceleration,
                             "|A a + dA v|, m/s^2")
      .def_property_readonly("max_path_error", &TaskSpaceReference::max_path_error,
                             "end-effector distance from the planned path, m")
      .def(
          "end_effector_path",
          [](const TaskSpaceReference& r, double t) {
            Vector3 p, dp, ddp;
            r.path().sample(t, p, dp, ddp);
            return py::make_tuple(VectorX(p), VectorX(dp), VectorX(ddp));
          },
          py::arg("t"), "planned (p (3,), dp (3,), ddp (3,)) of the end-effector at t, m");

  py::class_<DenseQP>(m, "DenseQP", "min 1/2 x'Hx + g'x s.t. CE x + ce0 = 0, CI x + ci0 >= 0.")
      .def_readonly("H", &DenseQP::H)
      .def_readonly("g", &DenseQP::g)
      .def_readonly("CE", &DenseQP::CE)
      .def_readonly("ce0", &DenseQP::ce0)
      .def_readonly("CI", &DenseQP::CI)
      .def_readonly("ci0", &DenseQP::ci0);

  py::enum_<ControllerMode>(m, "ControllerMode")
      .value("Qp", ControllerMode::Qp)
      .value("Baseline", ControllerMode::Baseline);
  py::enum_<Fallback>(m, "Fallback").value("StaticHold", Fallback::StaticHold).value("Zero", Fallback::Zero);

  py::class_<ControllerSettings>(m, "ControllerSettings", "Per-loop controller settings; see controller.hpp.")
      .def(py::init<>())
      .def_readwrite("kp", &ControllerSettings::kp, "PD position gain of eq. (23), 1/s^2")
      .def_readwrite("kd", &ControllerSettings::kd, "PD velocity gain, 1/s")
      .def_readwrite("kp_joint", &ControllerSettings::kp_joint, "(na,) per-joint kp, or empty")
      .def_readwrite("kd_joint", &ControllerSettings::kd_joint, "(na,) per-joint kd, or empty")
      .def_readwrite("min_normal_force", &ControllerSettings::min_normal_force, "N_L, N")
      .def_readwrite("min_normal_force_foot", &ControllerSettings::min_normal_force_foot, "(s,) per foot, or empty")
      .def_readwrite("friction_ratio", &ControllerSettings::friction_ratio, "zeta")
      .def_readwrite("friction_ratio_foot", &ControllerSettings::friction_ratio_foot, "(s,) per foot, or empty")
      .def_readwrite("friction_facets", &ControllerSettings::friction_facets, "3-D inscribed pyramid facets")
      .def_readwrite("closure_kp", &ControllerSettings::closure_kp,
                     "stage-1 feedback on foot drift, A u = -dA v - closure_kd A v - closure_kp c (1/s^2)")
      .def_readwrite("closure_kd", &ControllerSettings::closure_kd, "its velocity gain (1/s)")
      .def_readwrite("ee_position_gain", &ControllerSettings::ee_position_gain,
                     "1/s: integral re-targeting toward r_D(q_des) once the reference is at rest; 0 is off")
      .def_readwrite("ee_force_gain", &ControllerSettings::ee_force_gain,
                     "1/s: integral loop on the measured plane force (ControllerInput.plane_force); 0 is off")
      .def_readwrite("ee_backoff_gain", &ControllerSettings::ee_backoff_gain,
                     "1/s: during the move the force loop only backs off, this fast")
      .def_readwrite("ee_max_offset", &ControllerSettings::ee_max_offset, "m: bound on the loops' offset")
      .def_readwrite("control_period", &ControllerSettings::control_period, "s: the period of update()")
      .def_readwrite("estimate_environment", &ControllerSettings::estimate_environment,
                     "estimate k and n online from the measured force, and use the estimate")
      .def_readwrite("bound_margin", &ControllerSettings::bound_margin,
                     "relative margin inside N_L and zeta that the QP keeps, so they hold between samples")
      .def_readwrite("tau_min", &ControllerSettings::tau_min, "(na,), N m; empty: -model effort limits")
      .def_readwrite("tau_max", &ControllerSettings::tau_max, "(na,), N m; empty: +model effort limits")
      .def_readwrite("torque_weight", &ControllerSettings::torque_weight, "(na,) diagonal W, or empty")
      .def_readwrite("slack_weight", &ControllerSettings::slack_weight,
                     "w of the relaxed QP's error cost w eps^T (C^T M C) eps, eps the acceleration error in null(A) "
                     "(relative to W)")
      .def_readwrite("mode", &ControllerSettings::mode)
      .def_readwrite("fallback", &ControllerSettings::fallback)
      .def_readwrite("warm_start", &ControllerSettings::warm_start,
                     "try the last tick's active set first (the same answer, found faster)")
      .def_readwrite("reuse_certificate", &ControllerSettings::reuse_certificate,
                     "after a RELAXED tick, check its multipliers on the next ticks' rows before the solvers: a "
                     "Farkas certificate that (26) is still infeasible skips the solves that would find it so")
      .def_readwrite("certificate_memory", &ControllerSettings::certificate_memory,
                     "ticks after a RELAXED one that its multipliers are checked (>= 1): on the next tick first, "
                     "on later ones when the least-effort torque fails a row");

  py::class_<PlaneEstimatorSettings>(m, "PlaneEstimatorSettings", "See plane_estimator.hpp.")
      .def(py::init<>())
      .def_readwrite("forgetting", &PlaneEstimatorSettings::forgetting, "RLS forgetting factor per sample")
      .def_readwrite("min_force", &PlaneEstimatorSettings::min_force, "N: smaller forces are not used")
      .def_readwrite("normal_rate", &PlaneEstimatorSettings::normal_rate, "low-pass fraction of the normal")
      .def_readwrite("initial_covariance", &PlaneEstimatorSettings::initial_covariance, "RLS prior covariance")
      .def_readwrite("min_samples", &PlaneEstimatorSettings::min_samples, "samples before ready");
  py::class_<PlaneEstimator>(m, "PlaneEstimator",
                             "Online k and n of a compliant plane: RLS on F = k (d - n^T r_D), n from the force.")
      .def(py::init<const Vector3&, const Vector3&, double, const PlaneEstimatorSettings&>(), py::arg("point"),
           py::arg("normal"), py::arg("stiffness"), py::arg("settings") = PlaneEstimatorSettings())
      .def("update", &PlaneEstimator::update, py::arg("end_effector"), py::arg("force"),
           "end_effector (3,) m and the plane's force on it (3,) N, world; True when the sample was used")
      .def_property_readonly("ready", &PlaneEstimator::ready)
      .def_property_readonly("samples", &PlaneEstimator::samples)
      .def_property_readonly("normal", &PlaneEstimator::normal, "(3,)")
      .def_property_readonly("stiffness", &PlaneEstimator::stiffness, "N/m")
      .def_property_readonly("point", &PlaneEstimator::point, "(3,) m: a point of the plane at rest");
  py::class_<ControllerInput>(m, "ControllerInput")
      .def(py::init<const Model&>(), py::arg("model"))
      .def_readwrite("q", &ControllerInput::q, "(nq,)")
      .def_readwrite("v", &ControllerInput::v, "(nv,)")
      .def_readwrite("q_des", &ControllerInput::q_des, "(nq,)")
      .def_readwrite("v_des", &ControllerInput::v_des, "(nv,)")
      .def_readwrite("a_des", &ControllerInput::a_des, "(nv,)")
      .def_readwrite("plane_force", &ControllerInput::plane_force,
                     "(3,) N, world: the plane's force on the end-effector; NaN without a force sensor");
  py::class_<ControllerDiagnostics>(m, "ControllerDiagnostics")
      .def_readonly("qp_iterations", &ControllerDiagnostics::qp_iterations)
      .def_readonly("active_set_size", &ControllerDiagnostics::active_set_size)
      .def_readonly("solve_time", &ControllerDiagnostics::solve_time, "s")
      .def_readonly("slack_norm", &ControllerDiagnostics::slack_norm)
      .def_property_readonly("binding_family",
                             [](const ControllerDiagnostics& d) { return constraint_family_name(d.binding_family); })
      .def_readonly("margins_dropped", &ControllerDiagnostics::margins_dropped,
                    "RELAXED only once bound_margin was dropped")
      .def_readonly("warm_started", &ControllerDiagnostics::warm_started,
                    "the last QP was answered by the last tick's active set, or by up to three primal-dual corrections of it, "
                    "verified by its KKT conditions")
      .def_readonly("certified_infeasible", &ControllerDiagnostics::certified_infeasible,
                    "bound propagation over the torque box showed, with no solver, (26) infeasible (a row of "
                    "B^ tau = rhs out of reach) or the relaxed QP (a contact row)")
      .def_readonly("certified_by_last_multipliers", &ControllerDiagnostics::certified_by_last_multipliers,
                    "a recent RELAXED tick's relaxed-QP multipliers (within certificate_memory ticks), checked on "
                    "this tick's rows, showed (26) infeasible (a Farkas certificate), with no solver")
      .def_readonly("ee_offset", &ControllerDiagnostics::ee_offset, "(3,) m: the integral loops' target offset")
      .def_readonly("plane_stiffness", &ControllerDiagnostics::plane_stiffness, "N/m: k of the plane model in use")
      .def_readonly("plane_normal", &ControllerDiagnostics::plane_normal, "(3,) its normal")
      .def_property_readonly("active_families", [](const ControllerDiagnostics& d) {
        std::vector<std::string> out;
        for (int f : {kNormalForce, kFriction, kTorqueLimit})
          if (d.active_families & f) out.push_back(constraint_family_name(f));
        return out;
      });
  py::class_<ControllerOutput>(m, "ControllerOutput")
      .def(py::init<const Model&, const Stance&>(), py::arg("model"), py::arg("stance"))
      .def_readonly("tau", &ControllerOutput::tau, "(na,), N m")
      .def_readonly("normal_force", &ControllerOutput::normal_force, "(s,), N")
      .def_readonly("tangential_force", &ControllerOutput::tangential_force, "((d-1)*s,), N")
      .def_readonly("u", &ControllerOutput::u, "(nv,) desired accelerations")
      .def_readonly("status", &ControllerOutput::status)
      .def_readonly("diagnostics", &ControllerOutput::diagnostics);

  py::class_<Controller, TorqueController>(m, "Controller", "The per-loop minimum-effort controller (26).")
      .def(py::init([](std::shared_ptr<Model> model, const Stance& stance, const CompliantPlane* plane,
                       const ControllerSettings& s) {
             return new Controller(ModelPtr(std::move(model)), stance,
                                   plane ? std::optional<CompliantPlane>(*plane) : std::nullopt, s);
           }),
           py::arg("model"), py::arg("stance"), py::arg("plane") = nullptr,
           py::arg("settings") = ControllerSettings())
      .def("update", &Controller::update, py::arg("input"), py::arg("output"),
           py::call_guard<py::gil_scoped_release>(), "One loop; writes output, returns its Status.")
      .def(
          "solve",
          [](Controller& c, const VectorX& q, const VectorX& v, const VectorX& q_des, const VectorX& v_des,
             const VectorX& a_des, std::optional<Vector3> plane_force) {
            ControllerInput in(c.model());
            in.q = q, in.v = v, in.q_des = q_des, in.v_des = v_des, in.a_des = a_des;
            if (plane_force) in.plane_force = *plane_force;
            ControllerOutput out(c.model(), c.stance());
            c.update(in, out);
            return out;
          },
          py::arg("q"), py::arg("v"), py::arg("q_des"), py::arg("v_des"), py::arg("a_des"),
          py::arg("plane_force") = py::none(),
          "Convenience: update() on fresh Input/Output objects; returns the ControllerOutput. plane_force (3,) N: "
          "the measured force of the plane on the end-effector, or None")
      .def("reset_corrections", &Controller::reset_corrections, "clears the integral loops' end-effector offset")
      .def_property_readonly("plane", [](const Controller& c) -> py::object {
        if (!c.plane()) return py::none();
        return py::cast(*c.plane());
      }, "the plane model in use (a copy): the given one, or the online estimate")
      .def("set_reference", &Controller::set_reference, py::arg("reference"),
           "The trajectory compute() and the simulator track; safe while another thread runs the loop. "
           "Raises for a reference built on another model.")
      .def("model", [](const Controller& c) { return std::const_pointer_cast<Model>(c.shared_model()); },
           "the Model it was built on: the same object, shared")
      .def("stance", &Controller::stance, py::return_value_policy::reference_internal)
      .def("settings", &Controller::settings, py::return_value_policy::reference_internal)
      .def("contact_data", &Controller::contact_data, py::return_value_policy::reference_internal,
           "the constrained terms of the last update")
      .def("last_qp", &Controller::last_qp, py::return_value_policy::copy)
      .def_property_readonly("last_qp_relaxed", &Controller::last_qp_relaxed)
      .def("last_qp_solution", &Controller::last_qp_solution, py::return_value_policy::copy)
      .def_property_readonly("num_normal_rows", &Controller::num_normal_rows)
      .def_property_readonly("num_friction_rows", &Controller::num_friction_rows)
      .def_property_readonly("num_torque_rows", &Controller::num_torque_rows)
      .def_property_readonly("null_space_basis", &Controller::null_space_basis, "C, (nv, nv-m)")
      .def_property_readonly("projected_actuation", &Controller::projected_actuation, "B^, (nv-m, na)")
      .def_property_readonly("projected_rhs", &Controller::projected_rhs, "M^ u + h^_k, (nv-m,)")
      .def_property_readonly("tau_min", &Controller::tau_min)
      .def_property_readonly("tau_max", &Controller::tau_max)
      .def_property_readonly("min_normal_force", &Controller::min_normal_force)
      .def_property_readonly("friction_ratio", &Controller::friction_ratio)
      .def_property_readonly("qp_min_normal_force", &Controller::qp_min_normal_force, "(s,) N_L (1 + margin), N")
      .def_property_readonly("qp_friction_ratio", &Controller::qp_friction_ratio, "(s,) zeta (1 - margin)")
      .def_property_readonly("last_output", &Controller::last_output, py::return_value_policy::copy);

  py::class_<PathSample>(m, "PathSample")
      .def_readonly("t", &PathSample::t, "s")
      .def_readonly("status", &PathSample::status)
      .def_readonly("slack_norm", &PathSample::slack_norm)
      .def_property_readonly("binding_family",
                             [](const PathSample& s) { return constraint_family_name(s.binding_family); })
      .def_readonly("min_normal_force", &PathSample::min_normal_force, "N");
  py::class_<PathReport>(m, "PathReport", "Where along a path the QP (26) needs relaxed tracking.")
      .def_readonly("samples", &PathReport::samples)
      .def_readonly("relaxed", &PathReport::relaxed)
      .def_readonly("failed", &PathReport::failed)
      .def_readonly("worst_slack", &PathReport::worst_slack)
      .def_readonly("relaxed_intervals", &PathReport::relaxed_intervals, "[(t_start, t_end)], s")
      .def_property_readonly("feasible", &PathReport::feasible);
  m.def("check_path", &check_path, py::arg("controller"), py::arg("reference"), py::arg("t0"), py::arg("t1"),
        py::arg("n"), "Evaluate the controller's QP at n reference states of [t0, t1] (perfect tracking assumed).");

  py::class_<StatusWatchdogSettings>(m, "StatusWatchdogSettings", "See status_watchdog.hpp.")
      .def(py::init<>())
      .def_readwrite("max_unsafe_run", &StatusWatchdogSettings::max_unsafe_run, "unsafe ticks in a row that trip it")
      .def_readwrite("window", &StatusWatchdogSettings::window, "ticks in the sliding window")
      .def_readwrite("max_unsafe_in_window", &StatusWatchdogSettings::max_unsafe_in_window,
                     "unsafe ticks within the window that trip it");
  py::enum_<WatchdogTrip>(m, "WatchdogTrip")
      .value("NONE", WatchdogTrip::None)
      .value("UNSAFE_RUN", WatchdogTrip::UnsafeRun)
      .value("UNSAFE_SHARE", WatchdogTrip::UnsafeShare);
  py::class_<StatusWatchdog>(m, "StatusWatchdog",
                             "Trips when FAILED and INVALID_INPUT ticks last too long in a row or fill too much of a "
                             "sliding window.")
      .def(py::init<const StatusWatchdogSettings&>(), py::arg("settings") = StatusWatchdogSettings())
      .def("step", &StatusWatchdog::step, py::arg("status"), "Record one tick's Status; True once tripped.")
      .def("reset", &StatusWatchdog::reset)
      .def_property_readonly("tripped", &StatusWatchdog::tripped)
      .def_property_readonly("trip", &StatusWatchdog::trip)
      .def_property_readonly("unsafe_run", &StatusWatchdog::unsafe_run)
      .def_property_readonly("unsafe_in_window", &StatusWatchdog::unsafe_in_window);
}
