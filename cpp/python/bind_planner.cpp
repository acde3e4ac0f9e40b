// Bindings of the offline final-configuration planner (27).
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "legstiff/error.hpp"
#include "legstiff/planner.hpp"

namespace py = pybind11;
using namespace legstiff;

void bind_planner(py::module_& m) {
  py::enum_<PlannerBackend>(m, "PlannerBackend")
      .value("Ipopt", PlannerBackend::Ipopt)
      .value("NloptSlsqp", PlannerBackend::NloptSlsqp);
  py::enum_<PlannerStatus>(m, "PlannerStatus")
      .value("SOLVED", PlannerStatus::Solved)
      .value("INFEASIBLE", PlannerStatus::Infeasible)
      .value("MAX_ITERATIONS", PlannerStatus::MaxIterations)
      .value("FAILED", PlannerStatus::Failed);
  py::class_<PlannerTarget>(m, "PlannerTarget", "End-effector target of (27).")
      .def(py::init([](const Eigen::VectorXd& position, std::optional<Matrix3> orientation,
                       const std::string& orientation_frame) {
             PlannerTarget t;
             if (position.size() == 2)
               t.position = Vector3(position[0], position[1], 0.0);
             else if (position.size() == 3)
               t.position = position;
             else
               throw Error("target position must have 2 or 3 entries, got " + std::to_string(position.size()));
             t.orientation = orientation;
             t.orientation_frame = orientation_frame;
             return t;
           }),
           py::arg("position"), py::arg("orientation") = std::nullopt, py::arg("orientation_frame") = "",
           "position: r_Df, (2,) or (3,), m; orientation: (3, 3) world rotation of orientation_frame, optional")
      .def_readwrite("position", &PlannerTarget::position)
      .def_readwrite("orientation", &PlannerTarget::orientation)
      .def_readwrite("orientation_frame", &PlannerTarget::orientation_frame);
  py::class_<PlannerSettings>(m, "PlannerSettings", "Settings of (27); see planner.hpp.")
      .def(py::init<>())
      .def_readwrite("min_normal_force", &PlannerSettings::min_normal_force, "N_L, N")
      .def_readwrite("min_normal_force_foot", &PlannerSettings::min_normal_force_foot)
      .def_readwrite("friction_ratio", &PlannerSettings::friction_ratio, "zeta")
      .def_readwrite("friction_ratio_foot", &PlannerSettings::friction_ratio_foot)
      .def_readwrite("friction_facets", &PlannerSettings::friction_facets)
      .def_readwrite("tau_min", &PlannerSettings::tau_min, "(na,), N m")
      .def_readwrite("tau_max", &PlannerSettings::tau_max, "(na,), N m")
      .def_readwrite("q_min", &PlannerSettings::q_min, "(nq,)")
      .def_readwrite("q_max", &PlannerSettings::q_max, "(nq,)")
      .def_readwrite("static_stability", &PlannerSettings::static_stability)
      .def_readwrite("stability_margin", &PlannerSettings::stability_margin, "m")
      .def_readwrite("torque_weight", &PlannerSettings::torque_weight, "(na,)")
      .def_readwrite("posture_weight", &PlannerSettings::posture_weight)
      .def_readwrite("posture_reference", &PlannerSettings::posture_reference, "(nq,)")
      .def_readwrite("backend", &PlannerSettings::backend)
      .def_readwrite("max_iterations", &PlannerSettings::max_iterations)
      .def_readwrite("tolerance", &PlannerSettings::tolerance)
      .def_readwrite("feasibility_tolerance", &PlannerSettings::feasibility_tolerance);
  py::class_<PlannerResult>(m, "PlannerResult")
      .def_readonly("status", &PlannerResult::status)
      .def_readonly("q", &PlannerResult::q, "q_f, (nq,)")
      .def_readonly("tau", &PlannerResult::tau, "tau_f, (na,), N m")
      .def_readonly("lambda_", &PlannerResult::lambda, "foot reactions, (d*s,), N")
      .def_readonly("normal_force", &PlannerResult::normal_force, "(s,), N")
      .def_readonly("tangential_force", &PlannerResult::tangential_force, "((d-1)*s,), N")
      .def_readonly("cost", &PlannerResult::cost)
      .def_readonly("cost_history", &PlannerResult::cost_history, "objective per iteration")
      .def_readonly("iterations", &PlannerResult::iterations)
      .def_readonly("solve_time", &PlannerResult::solve_time, "s")
      .def_property_readonly("residuals",
                             [](const PlannerResult& r) {
                               py::dict d;
                               for (const auto& kv : r.residuals) d[py::str(kv.first)] = kv.second;
                               return d;
                             })
      .def_readonly("violated", &PlannerResult::violated)
      .def_readonly("message", &PlannerResult::message)
      .def_readonly("end_effector", &PlannerResult::end_effector, "(3,), m")
      .def_readonly("center_of_mass", &PlannerResult::center_of_mass, "(3,), m");
  m.def(
      "static_force_jacobian",
      [](const Model& model, const Stance& stance, const CompliantPlane* plane, const VectorX& q, const VectorX& lambda) {
        return static_force_jacobian(model, stance, plane ? std::optional<CompliantPlane>(*plane) : std::nullopt, q,
                                     lambda);
      },
      py::arg("model"), py::arg("stance"), py::arg("plane"), py::arg("q"), py::arg("lambda_"),
      "d(A^T lambda - h_k)/dq in raw q coordinates, (nv, nq), by the planner's central differences.");
  m.def(
      "plan_final_configuration",
      [](const Model& model, const Stance& stance, const CompliantPlane* plane, const std::string& end_effector,
         const PlannerTarget& target, const VectorX& q_initial, const PlannerSettings& s) {
        py::gil_scoped_release release;
        return plan_final_configuration(model, stance, plane ? std::optional<CompliantPlane>(*plane) : std::nullopt,
                                        end_effector, target, q_initial, s);
      },
      py::arg("model"), py::arg("stance"), py::arg("plane"), py::arg("end_effector"), py::arg("target"),
      py::arg("q_initial"), py::arg("settings") = PlannerSettings(),
      "Solve (27) from q_initial. Bad input raises ValueError; an infeasible target is a result whose status is "
      "INFEASIBLE and whose `violated` names the constraint families.");
}
