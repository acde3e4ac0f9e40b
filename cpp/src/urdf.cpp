#include "legstiff/urdf.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <tinyxml2.h>

#include "legstiff/error.hpp"

// A URDF reader on tinyxml2. Children are visited in alphabetical order of joint name, as urdfdom and
// Pinocchio do, so that the coordinate order matches theirs.
namespace legstiff {

namespace {

using tinyxml2::XMLElement;

struct Ctx {
  std::string source;
  UrdfOptions options;
  std::vector<std::string> notes;  // what the repair changed, for Model::notes
  std::map<std::string, Inertia> inertias;  // each link's, parsed once
  std::string where(const XMLElement* e) const { return source + " line " + std::to_string(e->GetLineNum()); }
};

std::vector<double> parse_numbers(const Ctx& c, const XMLElement* e, const char* attr, std::size_t n,
                                  const std::vector<double>& fallback) {
  const char* s = e->Attribute(attr);
  if (!s) {
    if (fallback.empty())
      throw Error(c.where(e) + ": <" + e->Name() + "> is missing attribute '" + attr + "'");
    return fallback;
  }
  std::istringstream is(s);
  std::vector<double> out;
  std::string tok;
  while (is >> tok) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(x))
      throw Error(c.where(e) + ": <" + e->Name() + " " + attr + "=\"" + s + "\"> is not a list of numbers");
    out.push_back(x);
  }
  if (out.size() != n)
    throw Error(c.where(e) + ": <" + e->Name() + " " + attr + "> has " + std::to_string(out.size()) +
                " numbers, expected " + std::to_string(n));
  return out;
}

double parse_number(const Ctx& c, const XMLElement* e, const char* attr, double fallback, bool required) {
  if (!e->Attribute(attr)) {
    if (required) throw Error(c.where(e) + ": <" + e->Name() + "> is missing attribute '" + attr + "'");
    return fallback;
  }
  return parse_numbers(c, e, attr, 1, {})[0];
}

SE3 parse_origin(const Ctx& c, const XMLElement* parent) {
  const XMLElement* o = parent->FirstChildElement("origin");
  if (!o) return SE3::Identity();
  const auto xyz = parse_numbers(c, o, "xyz", 3, {0, 0, 0});
  const auto rpy = parse_numbers(c, o, "rpy", 3, {0, 0, 0});
  const Matrix3 R = (Eigen::AngleAxisd(rpy[2], Vector3::UnitZ()) * Eigen::AngleAxisd(rpy[1], Vector3::UnitY()) *
                     Eigen::AngleAxisd(rpy[0], Vector3::UnitX()))
                        .toRotationMatrix();
  return SE3(R, Vector3(xyz[0], xyz[1], xyz[2]));
}

const char* required_name(const Ctx& c, const XMLElement* e) {
  const char* n = e->Attribute("name");
  if (!n || !*n) throw Error(c.where(e) + ": <" + e->Name() + "> has no 'name'");
  return n;
}

Inertia parse_inertial(Ctx& c, const XMLElement* link) {
  const XMLElement* in = link->FirstChildElement("inertial");
  const std::string name = link->Attribute("name");
  if (!in) return Inertia();
  if (const auto it = c.inertias.find(name); it != c.inertias.end()) return it->second;
  const XMLElement* mass_el = in->FirstChildElement("mass");
  const XMLElement* inertia_el = in->FirstChildElement("inertia");
  if (!mass_el) throw Error(c.where(in) + ": link '" + name + "' <inertial> has no <mass>");
  if (!inertia_el) throw Error(c.where(in) + ": link '" + name + "' <inertial> has no <inertia>");
  const double m = parse_number(c, mass_el, "value", 0.0, true);
  if (m < 0.0) throw Error(c.where(mass_el) + ": link '" + name + "' has negative mass " + std::to_string(m));
  const char* keys[] = {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"};
  double v[6];
  for (int k = 0; k < 6; ++k) v[k] = parse_number(c, inertia_el, keys[k], 0.0, true);
  Matrix3 I;
  I << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
  const Eigen::SelfAdjointEigenSolver<Matrix3> eig(I);
  const double lowest = eig.eigenvalues()[0];
  if (lowest < -1e-12) {
    char moment[32];
    std::snprintf(moment, sizeof moment, "%.3g", lowest);
    const std::string what = c.where(inertia_el) + ": link '" + name + "' has an inertia tensor that is not positive " +
                             "semi-definite (principal moment " + moment + " kg m^2)";
    if (!c.options.repair)
      throw Error(what + "; the opt-in repair (UrdfOptions::repair, Python repair=True) clamps moments down to -" +
                  std::to_string(c.options.inertia_round_off) + " kg m^2");
    if (lowest < -c.options.inertia_round_off)
      throw Error(what + ", beyond what the repair clamps (" + std::to_string(c.options.inertia_round_off) +
                  " kg m^2): the file needs fixing");
    I = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() * eig.eigenvectors().transpose();
    c.notes.push_back("repair: link '" + name + "': principal moment " + moment + " kg m^2 clamped to 0");
  }
  const SE3 M = parse_origin(c, in);
  return c.inertias.emplace(name, Inertia(m, M.p, M.R * I * M.R.transpose())).first->second;
}

struct JointInfo {
  const XMLElement* el;
  std::string name, type, parent, child;
};

// The mass and rotational inertia carried by a link and everything below it, as ModelBuilder::build judges a
// joint's subtree (a massless subtree makes the mass matrix singular).
void subtree_inertia(Ctx& c, const std::string& link, const std::multimap<std::string, JointInfo>& by_parent,
                     const std::map<std::string, const XMLElement*>& links, double& mass, double& rotational) {
  const Inertia I = parse_inertial(c, links.at(link));
  mass += I.mass;
  rotational += I.rotational.norm();
  for (auto it = by_parent.lower_bound(link); it != by_parent.upper_bound(link); ++it)
    subtree_inertia(c, it->second.child, by_parent, links, mass, rotational);
}

void add_subtree(Ctx& c, ModelBuilder& b, const std::string& link,
                 const std::multimap<std::string, JointInfo>& by_parent,
                 const std::map<std::string, const XMLElement*>& links) {
  std::vector<const JointInfo*> children;
  for (auto it = by_parent.lower_bound(link); it != by_parent.upper_bound(link); ++it) children.push_back(&it->second);
  std::sort(children.begin(), children.end(), [](const JointInfo* a, const JointInfo* b) { return a->name < b->name; });
  for (const JointInfo* j : children) {
    const XMLElement* child_el = links.at(j->child);
    const Inertia inertia = parse_inertial(c, child_el);
    const SE3 placement = parse_origin(c, j->el);
    if (j->type == "fixed") {
      b.add_fixed_body(link, placement, j->child, inertia);
    } else if (j->type == "revolute" || j->type == "continuous" || j->type == "prismatic") {
      Vector3 axis = Vector3::UnitX();
      if (const XMLElement* ax = j->el->FirstChildElement("axis")) {
        const auto a = parse_numbers(c, ax, "xyz", 3, {1, 0, 0});
        axis = Vector3(a[0], a[1], a[2]);
        if (axis.norm() < 1e-12) throw Error(c.where(ax) + ": joint '" + j->name + "' has a zero axis");
      }
      JointLimits lim;
      const XMLElement* le = j->el->FirstChildElement("limit");
      if (!le && j->type != "continuous")
        throw Error(c.where(j->el) + ": " + j->type + " joint '" + j->name + "' has no <limit>");
      if (le) {
        if (j->type != "continuous") {
          lim.lower = parse_number(c, le, "lower", 0.0, false);
          lim.upper = parse_number(c, le, "upper", 0.0, false);
          if (lim.lower > lim.upper)
            throw Error(c.where(le) + ": joint '" + j->name + "' has lower limit > upper limit");
        }
        const double eff = parse_number(c, le, "effort", 0.0, j->type != "continuous");
        const double vel = parse_number(c, le, "velocity", 0.0, j->type != "continuous");
        if (eff < 0.0 || vel < 0.0)
          throw Error(c.where(le) + ": joint '" + j->name + "' has a negative effort or velocity limit");
        if (eff > 0.0) lim.effort = eff;
        if (vel > 0.0) lim.velocity = vel;
      }
      // effort="0" is an actuator that can give no torque (Pinocchio's reading) or, in many files, "not given":
      // either way not an unbounded one, so it is an error unless the caller opts in. No effort at all (a
      // continuous joint without <limit>) is unbounded; both are noted.
      const bool zero_effort = le && le->Attribute("effort") && lim.effort == std::numeric_limits<double>::infinity();
      const std::string effort_note =
          "joint '" + j->name + "': " + (zero_effort ? "effort=\"0\" in the URDF read as unbounded on request"
                                                     : "no effort limit in the URDF, read as unbounded") +
          "; bound it with tau_min/tau_max of the controller and the planner, or a scenario's robot.torque_limits";
      const JointType type = j->type == "prismatic"    ? JointType::Prismatic
                             : j->type == "continuous" ? JointType::Continuous
                                                       : JointType::Revolute;
      double mass = 0.0, rotational = 0.0;
      if (c.options.repair) subtree_inertia(c, j->child, by_parent, links, mass, rotational);
      if (c.options.repair && !moves_inertia(type, mass, rotational)) {
        // Locked where the joint's range allows, nearest 0: the subtree carries nothing the dynamics could see.
        const double at = std::min(std::max(0.0, lim.lower), lim.upper);
        const Vector3 u = axis.normalized();
        const SE3 motion = j->type == "prismatic" ? SE3(Matrix3::Identity(), u * at)
                                                  : SE3(Eigen::AngleAxisd(at, u).toRotationMatrix(), Vector3::Zero());
        b.add_fixed_body(link, placement * motion, j->child, inertia);
        char at_text[32];
        std::snprintf(at_text, sizeof at_text, "%g", at);
        c.notes.push_back("repair: joint '" + j->name + "' locked at " + at_text + ": link '" + j->child +
                          "' and everything below it have no inertia");
      } else {
        if (zero_effort && !c.options.unbounded_zero_effort)
          throw Error(c.where(le) + ": joint '" + j->name + "' has effort=\"0\", an actuator that can give no torque; "
                      "give it its actuator's bound (effort > 0), or load with unbounded_zero_effort "
                      "(UrdfOptions; Python Model.from_urdf(..., unbounded_zero_effort=True)) to read it as unbounded");
        if (std::isinf(lim.effort)) b.add_note(effort_note);
        b.add_joint(j->name, type, link, placement, axis, j->child, inertia, lim);
      }
    } else {
      throw Error(c.where(j->el) + ": joint '" + j->name + "' has type '" + j->type +
                  "'; only revolute, continuous, prismatic and fixed joints are supported");
    }
    add_subtree(c, b, j->child, by_parent, links);
  }
}

}  // namespace

Model model_from_urdf_string(const std::string& xml, FloatingBase base, const Vector3& gravity,
                             const std::string& source, const UrdfOptions& options) {
  Ctx c{source, options, {}, {}};
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw Error("malformed URDF " + source + ": " + (doc.ErrorStr() ? doc.ErrorStr() : "XML parse error"));
  const XMLElement* robot = doc.FirstChildElement("robot");
  if (!robot) throw Error("malformed URDF " + source + ": no <robot> element");

  std::map<std::string, const XMLElement*> links;
  for (const XMLElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const std::string n = required_name(c, l);
    if (!links.emplace(n, l).second) throw Error(c.where(l) + ": duplicate link '" + n + "'");
  }
  if (links.empty()) throw Error("URDF " + source + " has no <link>");

  std::multimap<std::string, JointInfo> by_parent;
  std::map<std::string, std::string> parent_of;
  for (const XMLElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    JointInfo info;
    info.el = j;
    info.name = required_name(c, j);
    const char* type = j->Attribute("type");
    if (!type) throw Error(c.where(j) + ": joint '" + info.name + "' has no 'type'");
    info.type = type;
    const XMLElement* p = j->FirstChildElement("parent");
    const XMLElement* ch = j->FirstChildElement("child");
    if (!p || !p->Attribute("link")) throw Error(c.where(j) + ": joint '" + info.name + "' has no <parent link=...>");
    if (!ch || !ch->Attribute("link")) throw Error(c.where(j) + ": joint '" + info.name + "' has no <child link=...>");
    info.parent = p->Attribute("link");
    info.child = ch->Attribute("link");
    if (!links.count(info.parent))
      throw Error(c.where(j) + ": joint '" + info.name + "' names unknown parent link '" + info.parent + "'");
    if (!links.count(info.child))
      throw Error(c.where(j) + ": joint '" + info.name + "' names unknown child link '" + info.child + "'");
    if (!parent_of.emplace(info.child, info.parent).second)
      throw Error(c.where(j) + ": link '" + info.child + "' has more than one parent joint");
    by_parent.emplace(info.parent, info);
  }
  std::vector<std::string> roots;
  for (const auto& kv : links)
    if (!parent_of.count(kv.first)) roots.push_back(kv.first);
  if (roots.size() != 1) {
    // Name them: a second root is a link no joint reaches, which would otherwise be lost from the model.
    std::string names;
    for (const auto& r : roots) names += (names.empty() ? "'" : ", '") + r + "'";
    throw Error("URDF " + source + " must have exactly one root link, found " + std::to_string(roots.size()) +
                (roots.empty() ? " (every link has a parent: the joints form a cycle)" : ": " + names));
  }
  // Links on a cycle of joints have a parent but are not reached from the root.
  std::map<std::string, bool> reached{{roots[0], true}};
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& kv : parent_of)
      if (!reached.count(kv.first) && reached.count(kv.second)) grew = reached.emplace(kv.first, true).second;
  }
  if (reached.size() != links.size()) {
    std::string names;
    for (const auto& kv : links)
      if (!reached.count(kv.first)) names += (names.empty() ? "'" : ", '") + kv.first + "'";
    throw Error("URDF " + source + ": links " + names + " are not connected to the root link '" + roots[0] +
                "' (their joints form a cycle)");
  }

  const std::string& root = roots[0];
  const XMLElement* root_el = links.at(root);
  const std::string robot_name = robot->Attribute("name") ? robot->Attribute("name") : "robot";
  ModelBuilder b(robot_name, base, root, parse_inertial(c, root_el));
  b.set_gravity(gravity);
  add_subtree(c, b, root, by_parent, links);
  for (const std::string& note : c.notes) b.add_note(note);
  return b.build();
}

Model model_from_urdf(const std::string& path, FloatingBase base, const Vector3& gravity,
                      const UrdfOptions& options) {
  std::ifstream in(path);
  if (!in) throw Error("URDF file not found or unreadable: '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return model_from_urdf_string(ss.str(), base, gravity, "'" + path + "'", options);
}

}  // namespace legstiff
