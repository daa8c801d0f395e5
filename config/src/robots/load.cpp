// Robot models from robots/NAME.yaml + the URDF it names (see load.hpp and
// docs/robots/robot_files.md).

#include "backdrive/robots/load.hpp"

#include "urdf_reader.hpp"
#include "backdrive/config/yaml_section.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace backdrive::robots {

namespace {

using detail::Inertia;
using detail::Urdf;
using config::YamlSection;
namespace fs = std::filesystem;

constexpr const char* kTypes[] = {"five_bar", "screw_module", "cartesian_belt", "manus_vertical", "rigid_handle"};
constexpr double kBig = 1e9;  // "no limit" in ActuatorLimits

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

struct RobotFile {
  YamlSection root;
  YamlSection robot;
  std::string type;
  fs::path dir;
};

RobotFile open_robot(const fs::path& yaml, const char* expected_type) {
  YamlSection root = config::load_yaml_file(yaml);
  YamlSection robot = root.section("robot");
  const std::string type = robot.word("type");
  bool known = false;
  std::string list;
  for (const char* t : kTypes) {
    known = known || type == t;
    list += (list.empty() ? "" : ", ") + std::string(t);
  }
  if (!known)
    robot.fail("type", "unknown robot type '" + type + "' (expected one of: " + list + ")");
  if (expected_type != nullptr && type != expected_type) {
    robot.fail("type", "is '" + type + "' but a " + expected_type + " model was asked for");
  }
  fs::path dir = yaml.parent_path();
  return {root, robot, type, dir};
}

fs::path resolve(const RobotFile& r, const std::string& key) {
  const fs::path rel = r.robot.word(key);
  const fs::path p = rel.is_absolute() ? rel : r.dir / rel;
  // The error_code form: a name the file system refuses (too long, a loop)
  // is this file's error too, not a std::filesystem_error (found by
  // tests/fuzz/fuzz_robot_yaml; its input is in the corpus).
  std::error_code ec;
  const bool there = fs::exists(p, ec);
  if (ec) r.robot.fail(key, "file '" + p.string() + "': " + ec.message());
  if (!there) r.robot.fail(key, "file '" + p.string() + "' not found");
  return p;
}

Eigen::Isometry3d rot_z(double angle) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

/// A body that moves in the x-y plane, expressed in a frame turned by `angle`.
PlanarBody planar_body(const Inertia& in, double frame_angle) {
  const Inertia c = detail::transformed(in, rot_z(-frame_angle));
  PlanarBody b;
  b.mass = c.mass;
  b.com = c.com.head<2>();
  b.inertia_com = c.inertia_com(2, 2);
  return b;
}

bool is_rotary(const urdf::Joint& j) {
  return j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS;
}

/// A planar joint: axis +z and an origin that only turns about z. Returns the yaw.
double planar_yaw(const Urdf& u, const urdf::Joint& j, bool check_axis) {
  const Eigen::Isometry3d t = u.origin(j);
  if (std::abs(t.linear()(2, 2) - 1.0) > 1e-9) {
    u.fail(Urdf::joint_element(j) + " <origin>",
           "rpy may only turn about z (the robot moves in the x-y plane)");
  }
  if (check_axis && (u.axis(j) - Eigen::Vector3d::UnitZ()).norm() > 1e-9) {
    u.fail(Urdf::joint_element(j) + " <axis>",
           "expected xyz=\"0 0 1\" (planar joints turn about +z)");
  }
  return std::atan2(t.linear()(1, 0), t.linear()(0, 0));
}

template <int N>
std::array<JointFriction, N> read_friction(const RobotFile& r) {
  std::array<JointFriction, N> out{};
  const auto s = r.robot.optional_section("friction");
  if (!s) return out;
  s->allow_only({"coulomb", "viscous", "smoothing_velocity", "coulomb_profile"});
  const auto nn = static_cast<std::size_t>(N);
  const auto coulomb = s->numbers_or("coulomb", std::vector<double>(nn, 0.0), 0.0, 1e4);
  const auto viscous = s->numbers_or("viscous", std::vector<double>(nn, 0.0), 0.0, 1e5);
  const auto smooth = s->numbers_or("smoothing_velocity", std::vector<double>(nn, 1e-3), 1e-9, 1e3);
  for (std::size_t i = 0; i < nn; ++i) {
    out[i].coulomb = coulomb[i];
    out[i].viscous = viscous[i];
    out[i].smoothing_velocity = smooth[i];
  }
  if (!s->has("coulomb_profile")) return out;
  const YAML::Node prof = s->raw("coulomb_profile");
  const std::string el = s->element("coulomb_profile");
  auto fill = [&](JointFriction& f, const YAML::Node& n, const std::string& e) {
    const auto pairs = s->pairs(n, e, 0.0, 1e4);
    if (pairs.size() > static_cast<std::size_t>(JointFriction::kMaxProfilePoints)) {
      throw ConfigError(s->file(), e,
                        "at most " + std::to_string(JointFriction::kMaxProfilePoints) + " points");
    }
    f.profile_size = static_cast<int>(pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      f.profile_position[k] = pairs[k].first;
      f.profile_coulomb[k] = pairs[k].second;
    }
  };
  if constexpr (N == 1) {
    fill(out[0], prof, el);
  } else {
    if (!prof.IsSequence() || prof.size() != nn) {
      throw ConfigError(s->file(), el,
                        "expected one list of [position, value] pairs per joint (" +
                            std::to_string(N) + "), ~ for none");
    }
    for (std::size_t i = 0; i < nn; ++i) {
      if (prof[i].IsNull()) continue;
      fill(out[i], prof[i], el + "[" + std::to_string(i) + "]");
    }
  }
  return out;
}

template <int N>
void read_workspace(const RobotFile& r, Vector<N>& lo, Vector<N>& hi, bool required) {
  const auto s = required ? std::optional<YamlSection>(r.robot.section("workspace"))
                          : r.robot.optional_section("workspace");
  if (!s) return;
  s->allow_only({"min", "max"});
  const auto nn = static_cast<std::size_t>(N);
  lo = config::to_vector<N>(s->numbers("min", nn, -100.0, 100.0));
  hi = config::to_vector<N>(s->numbers("max", nn, -100.0, 100.0));
  for (int i = 0; i < N; ++i) {
    if (!(lo[i] < hi[i])) s->fail("max", "entry " + std::to_string(i) + " must exceed min");
  }
}

/// Limits of an actuated joint from its URDF <limit> (continuous: unbounded).
template <int N>
void read_joint_limits(const Urdf& u, const urdf::Joint& j, int i, ActuatorLimits<N>& l) {
  const auto& lim = u.limits(j);
  if (j.type == urdf::Joint::CONTINUOUS) {
    l.q_min[i] = -kBig;
    l.q_max[i] = kBig;
  } else {
    if (!(lim.lower < lim.upper))
      u.fail(Urdf::joint_element(j) + " <limit>", "expected lower < upper");
    l.q_min[i] = lim.lower;
    l.q_max[i] = lim.upper;
  }
  if (!(lim.effort > 0.0))
    u.fail(Urdf::joint_element(j) + " <limit>",
           "expected effort > 0 (the continuous torque or force)");
  if (!(lim.velocity > 0.0)) u.fail(Urdf::joint_element(j) + " <limit>", "expected velocity > 0");
  l.tau_continuous[i] = lim.effort;
  l.qd_max[i] = lim.velocity;
}

/// actuators.peak_torque (default: the continuous effort) and torque_constant.
template <int N>
void read_peak_and_kt(const YamlSection& act, ActuatorLimits<N>& l, Vector<N>& kt,
                      double scale = 1.0) {
  const auto nn = static_cast<std::size_t>(N);
  std::vector<double> cont(nn);
  for (std::size_t i = 0; i < nn; ++i) cont[i] = l.tau_continuous[static_cast<int>(i)] * scale;
  const auto peak = act.numbers_or("peak_torque", cont, 0.0, 1e5);
  for (std::size_t i = 0; i < nn; ++i) {
    if (peak[i] < cont[i] * (1.0 - 1e-9)) {
      act.fail("peak_torque", "entry " + std::to_string(i) + " = " + fmt(peak[i]) +
                                  " is below the continuous limit " + fmt(cont[i]));
    }
    l.tau_peak[static_cast<int>(i)] = peak[i] / scale;
  }
  kt = config::to_vector<N>(
      act.numbers_or("torque_constant", std::vector<double>(nn, 0.0), 0.0, 1e3));
}

}  // namespace

// ---------------------------------------------------------------------------

RobotInfo read_robot_info(const fs::path& yaml_file) {
  const RobotFile r = open_robot(yaml_file, nullptr);
  RobotInfo info;
  info.yaml_file = yaml_file;
  info.type = r.type;
  info.name = r.robot.word_or("name", yaml_file.stem().string());
  if (r.type != "manus_vertical") {
    info.urdf_file = resolve(r, "urdf");
    info.files.push_back(info.urdf_file);
  } else {
    for (const char* part : {"planar", "vertical"}) {
      const fs::path part_file = resolve(r, part);
      if (open_robot(part_file, nullptr).type == "manus_vertical") {
        r.robot.fail(part, "names another manus_vertical file (" + part_file.string() + "); a part is a single robot");
      }
      info.files.push_back(part_file);
      for (const auto& f : read_robot_info(part_file).files) info.files.push_back(f);
    }
  }
  return info;
}

FiveBar load_five_bar(const fs::path& yaml_file) {
  const RobotFile r = open_robot(yaml_file, "five_bar");
  r.robot.allow_only({"name", "type", "urdf", "five_bar", "friction", "actuators", "workspace"});
  const Urdf u = Urdf::load(resolve(r, "urdf"));
  const YamlSection fb = r.robot.section("five_bar");
  fb.allow_only({"actuated_joints", "distal_joints", "closure_links", "handle_link", "loop",
                 "assembly", "ik_branch", "gravity_world", "singular_sigma_min",
                 "singular_loop_sin_min"});
  const auto actuated = fb.words("actuated_joints", 2);
  const auto distal = fb.words("distal_joints", 2);
  const auto closure = fb.words("closure_links", 2);
  const std::string handle_link = fb.word("handle_link");
  const std::string loop = fb.word_or("loop", "general");
  if (loop != "general" && loop != "parallelogram")
    fb.fail("loop", "expected 'general' or 'parallelogram'");

  FiveBar m;
  m.loop = loop == "parallelogram" ? FiveBarLoop::kParallelogram : FiveBarLoop::kGeneral;
  std::string base_link;
  std::array<double, 2> beta{};
  const urdf::Link* distal0 = nullptr;
  for (std::size_t i = 0; i < 2; ++i) {
    const int ii = static_cast<int>(i);
    const std::string idx = "[" + std::to_string(i) + "]";
    const urdf::Joint& ja = u.joint(actuated[i], fb, "actuated_joints" + idx);
    if (!is_rotary(ja)) {
      u.fail(Urdf::joint_element(ja),
             std::string("is ") + Urdf::type_name(ja.type) +
                 ", expected revolute or continuous (an actuated five-bar joint)");
    }
    if (i == 0) base_link = ja.parent_link_name;
    if (ja.parent_link_name != base_link) {
      u.fail(Urdf::joint_element(ja), "parent is '" + ja.parent_link_name +
                                          "', expected the base link '" + base_link +
                                          "' (both actuated joints sit on the base)");
    }
    const double yaw_a = planar_yaw(u, ja, true);
    m.base[i] = u.origin(ja).translation().head<2>();
    read_joint_limits<2>(u, ja, ii, m.limits);

    const urdf::Joint& jd = u.joint(distal[i], fb, "distal_joints" + idx);
    if (!is_rotary(jd)) {
      u.fail(Urdf::joint_element(jd),
             std::string("is ") + Urdf::type_name(jd.type) +
                 ", expected revolute or continuous (a passive five-bar joint)");
    }
    if (jd.parent_link_name != ja.child_link_name) {
      u.fail(Urdf::joint_element(jd), "parent is '" + jd.parent_link_name + "', expected '" +
                                          ja.child_link_name + "' (the proximal link that " +
                                          ja.name + " drives)");
    }
    planar_yaw(u, jd, true);
    const Vector2 tip = u.origin(jd).translation().head<2>();
    m.proximal_length[ii] = tip.norm();
    if (!(m.proximal_length[ii] > 1e-6)) {
      u.fail(Urdf::joint_element(jd) + " <origin>",
             "must be away from the actuated axis (proximal link length > 0)");
    }
    const double alpha = planar::angle_of(tip);
    m.proximal_offset[ii] = yaw_a + alpha;

    const urdf::Link& prox = u.link(ja.child_link_name, fb, "actuated_joints" + idx);
    std::vector<std::string> moving;
    const Inertia prox_in = u.rigid_inertia(prox, &moving);
    for (const auto& mv : moving) {
      if (mv != jd.name) {
        u.fail("joint '" + mv + "'", "moves relative to the proximal link '" + prox.name +
                                         "' but is not part of the five-bar (only " + jd.name +
                                         " may)");
      }
    }
    m.proximal[i] = planar_body(prox_in, alpha);

    const urdf::Link& dist = u.link(jd.child_link_name, fb, "distal_joints" + idx);
    const auto c_pose = u.fixed_pose(dist, closure[i]);
    if (!c_pose) {
      fb.fail("closure_links" + idx, "link '" + closure[i] + "' is not fixed to the distal link '" +
                                         dist.name + "' in " + u.file());
    }
    const Vector2 c_local = c_pose->translation().head<2>();
    m.distal_length[ii] = c_local.norm();
    if (!(m.distal_length[ii] > 1e-6)) {
      fb.fail("closure_links" + idx,
              "the closure point coincides with the distal joint (length 0)");
    }
    beta[i] = planar::angle_of(c_local);
    moving.clear();
    const Inertia dist_in = u.rigid_inertia(dist, &moving);
    if (!moving.empty()) {
      u.fail("joint '" + moving.front() + "'", "moves relative to the distal link '" + dist.name +
                                                   "'; a five-bar's distal links end the chain");
    }
    m.distal[i] = planar_body(dist_in, beta[i]);
    if (i == 0) distal0 = &dist;
  }
  const auto h_pose = u.fixed_pose(*distal0, handle_link);
  if (!h_pose) {
    fb.fail("handle_link", "link '" + handle_link + "' is not fixed to the distal link '" +
                               distal0->name + "' (of " + actuated[0] + ") in " + u.file());
  }
  m.handle = planar::rotate(-beta[0], Vector2(h_pose->translation().head<2>()));
  if (!(m.handle.norm() > 1e-6))
    fb.fail("handle_link", "the handle coincides with the distal joint");

  m.assembly = fb.sign_or("assembly", 1);
  const auto branch = fb.numbers_or("ik_branch", {1.0, 1.0}, -1.0, 1.0);
  for (std::size_t i = 0; i < 2; ++i) {
    if (branch[i] != 1.0 && branch[i] != -1.0) fb.fail("ik_branch", "entries must be +1 or -1");
    m.ik_branch[i] = branch[i] > 0 ? 1 : -1;
  }
  m.gravity_world = config::to_vector<2>(fb.numbers_or("gravity_world", {0.0, 0.0}, -100.0, 100.0));
  m.singular_sigma_min = fb.number_or("singular_sigma_min", m.singular_sigma_min, 1e-12, 10.0);
  m.singular_loop_sin_min =
      fb.number_or("singular_loop_sin_min", m.singular_loop_sin_min, 1e-12, 1.0);

  if (m.loop == FiveBarLoop::kParallelogram) {
    const double scale = m.proximal_length.sum();
    const double tol = 1e-6 * scale;
    if ((m.base[0] - m.base[1]).norm() > tol) {
      fb.fail("loop", "parallelogram needs coaxial actuated joints, but " + actuated[0] + " and " +
                          actuated[1] + " are " + fmt((m.base[0] - m.base[1]).norm()) + " m apart");
    }
    if (std::abs(m.proximal_length[0] - m.distal_length[1]) > tol ||
        std::abs(m.proximal_length[1] - m.distal_length[0]) > tol) {
      fb.fail("loop", "parallelogram needs proximal 1 = distal 2 and proximal 2 = distal 1, got " +
                          fmt(m.proximal_length[0]) + " / " + fmt(m.distal_length[1]) + " and " +
                          fmt(m.proximal_length[1]) + " / " + fmt(m.distal_length[0]) + " m");
    }
  }

  const auto act = r.robot.optional_section("actuators");
  if (act) {
    act->allow_only({"rotor_inertia", "peak_torque", "torque_constant"});
    m.rotor_inertia =
        config::to_vector<2>(act->numbers_or("rotor_inertia", {0.0, 0.0}, 0.0, 100.0));
    read_peak_and_kt<2>(*act, m.limits, m.torque_constant);
  } else {
    m.limits.tau_peak = m.limits.tau_continuous;
  }
  m.joint_friction = read_friction<2>(r);
  read_workspace<2>(r, m.workspace_min, m.workspace_max, true);

  // The workspace must be reachable, regular and within the joint limits on the chosen branches.
  const YamlSection ws = r.robot.section("workspace");
  for (int k = 0; k < 5; ++k) {
    const Vector2 x = k == 4 ? Vector2(0.5 * (m.workspace_min + m.workspace_max))
                             : Vector2((k & 1) ? m.workspace_max[0] : m.workspace_min[0],
                                       (k & 2) ? m.workspace_max[1] : m.workspace_min[1]);
    std::ostringstream point;
    point << '(' << x[0] << ", " << x[1] << ')';
    const std::string where = point.str();
    const auto ik = inverse_kinematics(m, x);
    if (!ik.ok) {
      ws.fail("", "point " + where +
                      " is out of reach or singular for this five-bar on ik_branch/assembly " +
                      std::to_string(m.ik_branch[0]) + "/" + std::to_string(m.ik_branch[1]) + "/" +
                      std::to_string(m.assembly));
    }
    for (int i = 0; i < 2; ++i) {
      if (ik.q[i] < m.limits.q_min[i] || ik.q[i] > m.limits.q_max[i]) {
        ws.fail("", "point " + where + " needs " + actuated[static_cast<std::size_t>(i)] + " = " +
                        fmt(ik.q[i]) + " rad, outside its URDF limits [" + fmt(m.limits.q_min[i]) +
                        ", " + fmt(m.limits.q_max[i]) + "]");
      }
    }
  }
  return m;
}

ScrewModule load_screw_module(const fs::path& yaml_file) {
  const RobotFile r = open_robot(yaml_file, "screw_module");
  r.robot.allow_only({"name", "type", "urdf", "screw_module", "friction", "actuators"});
  const Urdf u = Urdf::load(resolve(r, "urdf"));
  const YamlSection sm = r.robot.section("screw_module");
  sm.allow_only({"motor_joint", "nut_joint", "lead", "gravity"});
  ScrewModule m;
  m.lead = sm.number("lead", 1e-6, 1.0);
  m.gravity_accel = sm.number_or("gravity", m.gravity_accel, 0.0, 100.0);
  const double ratio = m.ratio();

  const urdf::Joint& motor = u.joint(sm.word("motor_joint"), sm, "motor_joint");
  if (!is_rotary(motor)) {
    u.fail(Urdf::joint_element(motor), std::string("is ") + Urdf::type_name(motor.type) +
                                           ", expected revolute or continuous (the screw's motor)");
  }
  const auto& mlim = u.limits(motor);
  if (!(mlim.effort > 0.0))
    u.fail(Urdf::joint_element(motor) + " <limit>",
           "expected effort > 0 (continuous motor torque, N·m)");
  if (!(mlim.velocity > 0.0))
    u.fail(Urdf::joint_element(motor) + " <limit>", "expected velocity > 0 (rad/s)");
  m.limits.tau_continuous[0] = mlim.effort;
  m.limits.qd_max[0] = mlim.velocity;
  const Eigen::Vector3d a = u.axis(motor).normalized();
  const urdf::Link& rotor = u.link(motor.child_link_name, sm, "motor_joint");
  std::vector<std::string> moving;
  const Inertia rin = u.rigid_inertia(rotor, &moving);
  if (!moving.empty()) {
    u.fail("joint '" + moving.front() + "'", "moves relative to the rotor '" + rotor.name + "'");
  }
  const Eigen::Vector3d c = rin.com;
  m.rotor_inertia =
      a.dot((rin.inertia_com +
             rin.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose())) *
            a);

  const urdf::Joint& nut = u.joint(sm.word("nut_joint"), sm, "nut_joint");
  if (nut.type != urdf::Joint::PRISMATIC) {
    u.fail(Urdf::joint_element(nut),
           std::string("is ") + Urdf::type_name(nut.type) + ", expected prismatic (the nut)");
  }
  if (nut.parent_link_name != motor.parent_link_name) {
    u.fail(Urdf::joint_element(nut), "parent is '" + nut.parent_link_name + "', expected '" +
                                         motor.parent_link_name +
                                         "' (the module frame that carries the motor)");
  }
  const Eigen::Isometry3d nut_origin = u.origin(nut);
  if ((nut_origin.linear() * u.axis(nut) - Eigen::Vector3d::UnitZ()).norm() > 1e-9) {
    u.fail(Urdf::joint_element(nut) + " <axis>",
           "must point along +z of the module frame (the nut lifts the handle)");
  }
  const auto& nlim = u.limits(nut);
  if (!(nlim.lower < nlim.upper))
    u.fail(Urdf::joint_element(nut) + " <limit>", "expected lower < upper (the travel, m)");
  if (nut.mimic) {
    if (nut.mimic->joint_name != motor.name) {
      u.fail(Urdf::joint_element(nut) + " <mimic>",
             "mimics '" + nut.mimic->joint_name + "', expected the motor '" + motor.name + "'");
    }
    if (std::abs(nut.mimic->multiplier - ratio) > 1e-6 * ratio ||
        std::abs(nut.mimic->offset) > 1e-12) {
      u.fail(Urdf::joint_element(nut) + " <mimic>",
             "multiplier " + fmt(nut.mimic->multiplier) + " m/rad, offset " +
                 fmt(nut.mimic->offset) + " disagree with robot.screw_module.lead " + fmt(m.lead) +
                 " m/turn in " + r.robot.file() + " (expected multiplier " + fmt(ratio) +
                 ", offset 0)");
    }
  }
  const urdf::Link& carriage = u.link(nut.child_link_name, sm, "nut_joint");
  moving.clear();
  m.moving_mass = u.rigid_inertia(carriage, &moving).mass;
  if (!moving.empty()) {
    u.fail("joint '" + moving.front() + "'",
           "moves relative to the carriage '" + carriage.name + "'");
  }
  m.z_offset = nut_origin.translation().z();
  m.workspace_min[0] = m.z_offset + nlim.lower;
  m.workspace_max[0] = m.z_offset + nlim.upper;
  m.limits.q_min[0] = nlim.lower / ratio;
  m.limits.q_max[0] = nlim.upper / ratio;

  const auto act = r.robot.optional_section("actuators");
  if (act) {
    act->allow_only({"peak_torque", "torque_constant"});
    read_peak_and_kt<1>(*act, m.limits, m.torque_constant);
  } else {
    m.limits.tau_peak = m.limits.tau_continuous;
  }
  m.nut_friction = read_friction<1>(r)[0];
  return m;
}

CartesianBelt load_cartesian_belt(const fs::path& yaml_file) {
  const RobotFile r = open_robot(yaml_file, "cartesian_belt");
  r.robot.allow_only(
      {"name", "type", "urdf", "cartesian_belt", "friction", "actuators", "workspace"});
  const Urdf u = Urdf::load(resolve(r, "urdf"));
  const YamlSection cb = r.robot.section("cartesian_belt");
  cb.allow_only({"joints", "pulley_radius", "motor_inertia", "pulley_inertia", "pulleys_per_module",
                 "origin", "gravity_world"});
  CartesianBelt m;
  m.pulley_radius = cb.number("pulley_radius", 1e-4, 1.0);
  const auto motor = cb.numbers("motor_inertia", 2, 0.0, 1.0);
  const auto pulley = cb.numbers_or("pulley_inertia", {0.0, 0.0}, 0.0, 1.0);
  const auto count = cb.numbers_or("pulleys_per_module", {6.0, 6.0}, 0.0, 100.0);
  m.origin = config::to_vector<2>(cb.numbers_or("origin", {0.0, 0.0}, -100.0, 100.0));
  m.gravity_world = config::to_vector<2>(cb.numbers_or("gravity_world", {0.0, 0.0}, -100.0, 100.0));
  const auto joints = cb.words("joints", 2);
  std::string base_link;
  for (std::size_t i = 0; i < 2; ++i) {
    const int ii = static_cast<int>(i);
    if (count[i] != std::floor(count[i])) cb.fail("pulleys_per_module", "expected whole numbers");
    // 004 eq. (4): I_m1 = I_m + 6 I_p, the motor and the pulleys on the module's shafts.
    m.shaft_inertia[ii] = motor[i] + count[i] * pulley[i];
    const urdf::Joint& j = u.joint(joints[i], cb, "joints[" + std::to_string(i) + "]");
    if (j.type != urdf::Joint::PRISMATIC) {
      u.fail(Urdf::joint_element(j),
             std::string("is ") + Urdf::type_name(j.type) + ", expected prismatic (a belt axis)");
    }
    if (i == 0) base_link = j.parent_link_name;
    if (j.parent_link_name != base_link) {
      u.fail(Urdf::joint_element(j),
             "parent is '" + j.parent_link_name + "', expected the base link '" + base_link + "'");
    }
    const Eigen::Vector3d want = i == 0 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    if ((u.origin(j).linear() * u.axis(j) - want).norm() > 1e-9) {
      u.fail(Urdf::joint_element(j) + " <axis>", std::string("must point along +") +
                                                     (i == 0 ? "x" : "y") +
                                                     " of the base (004 eq. (1): x = d1, y = d2)");
    }
    read_joint_limits<2>(u, j, ii, m.limits);
    const urdf::Link& child = u.link(j.child_link_name, cb, "joints[" + std::to_string(i) + "]");
    std::vector<std::string> moving;
    m.translating_mass[ii] = u.rigid_inertia(child, &moving).mass;
    if (!moving.empty())
      u.fail("joint '" + moving.front() + "'", "moves relative to '" + child.name + "'");
  }
  const auto act = r.robot.section("actuators");
  act.allow_only({"rated_torque", "peak_torque", "torque_constant"});
  const auto rated = act.numbers("rated_torque", 2, 1e-9, 1e4);
  for (std::size_t i = 0; i < 2; ++i) {
    const double force = rated[i] / m.pulley_radius;
    const int ii = static_cast<int>(i);
    if (std::abs(m.limits.tau_continuous[ii] - force) > 1e-3 * force) {
      u.fail("joint '" + joints[i] + "' <limit>",
             "effort " + fmt(m.limits.tau_continuous[ii]) +
                 " N disagrees with robot.actuators.rated_torque / "
                 "pulley_radius = " +
                 fmt(force) + " N in " + r.robot.file());
    }
    m.motor_rated_torque[ii] = rated[i];
  }
  read_peak_and_kt<2>(act, m.limits, m.torque_constant, m.pulley_radius);
  m.motor_peak_torque = m.limits.tau_peak * m.pulley_radius;
  m.joint_friction = read_friction<2>(r);
  m.workspace_min = m.origin + m.limits.q_min;
  m.workspace_max = m.origin + m.limits.q_max;
  read_workspace<2>(r, m.workspace_min, m.workspace_max, false);
  return m;
}

RigidHandle load_rigid_handle(const fs::path& yaml_file) {
  const RobotFile r = open_robot(yaml_file, "rigid_handle");
  r.robot.allow_only({"name", "type", "urdf", "rigid_handle"});
  const Urdf u = Urdf::load(resolve(r, "urdf"));
  const YamlSection h = r.robot.section("rigid_handle");
  h.allow_only({"joint", "gravity_world", "linear_viscous", "angular_viscous", "peak_force_N", "peak_torque_Nm",
                "max_speed", "max_angular_speed", "singular_sigma_min"});
  const urdf::Joint& j = u.joint(h.word("joint"), h, "joint");
  if (j.type != urdf::Joint::FLOATING) {
    u.fail(Urdf::joint_element(j),
           std::string("is ") + Urdf::type_name(j.type) + ", expected floating (a free rigid body, 6 DOF)");
  }
  const urdf::Link& body = u.link(j.child_link_name, h, "joint");
  std::vector<std::string> moving;
  const Inertia in = u.rigid_inertia(body, &moving);
  if (!moving.empty()) u.fail("joint '" + moving.front() + "'", "moves relative to the handle '" + body.name + "'");
  if (!(in.mass > 0.0)) u.fail(Urdf::link_element(body) + " <inertial>", "expected a mass > 0");
  // The model's coordinates are the centre of mass and the body's principal axes.
  if (in.com.norm() > 1e-9) {
    u.fail(Urdf::link_element(body) + " <inertial> <origin>",
           "expected xyz=\"0 0 0\": the handle is held at its centre of mass (the model's p)");
  }
  const Eigen::Matrix3d ic = in.inertia_com;
  if (std::abs(ic(0, 1)) + std::abs(ic(0, 2)) + std::abs(ic(1, 2)) > 1e-12 * ic.trace()) {
    u.fail(Urdf::link_element(body) + " <inertia>",
           "expected ixy = ixz = iyz = 0: the link frame is the body's principal axes");
  }
  RigidHandle m;
  m.mass = in.mass;
  m.inertia = ic.diagonal();
  for (int i = 0; i < 3; ++i) {
    if (!(m.inertia[i] > 0.0)) u.fail(Urdf::link_element(body) + " <inertia>", "expected ixx, iyy, izz > 0");
  }
  m.gravity_world = config::to_vector<3>(h.numbers_or("gravity_world", {0.0, 0.0, -9.81}, -100.0, 100.0));
  m.linear_viscous = h.number_or("linear_viscous", 0.0, 0.0, 1e4);
  m.angular_viscous = h.number_or("angular_viscous", 0.0, 0.0, 1e3);
  m.singular_sigma_min = h.number_or("singular_sigma_min", 0.1, 1e-6, 0.9);
  const double force = h.number("peak_force_N", 1e-6, 1e5);
  const double torque = h.number("peak_torque_Nm", 1e-6, 1e4);
  const double speed = h.number_or("max_speed", 2.0, 1e-6, 100.0);
  const double turn = h.number_or("max_angular_speed", 10.0, 1e-6, 1000.0);
  for (int i = 0; i < 3; ++i) {
    m.limits.tau_continuous[i] = m.limits.tau_peak[i] = force;
    m.limits.tau_continuous[i + 3] = m.limits.tau_peak[i + 3] = torque;
    m.limits.qd_max[i] = speed;
    m.limits.qd_max[i + 3] = turn;
  }
  return m;
}

ManusVertical load_manus_vertical(const fs::path& yaml_file) {
  const RobotFile r = open_robot(yaml_file, "manus_vertical");
  r.robot.allow_only({"name", "type", "planar", "vertical", "carried_mass"});
  ManusVertical m;
  m.planar = load_five_bar(resolve(r, "planar"));
  m.vertical = load_screw_module(resolve(r, "vertical"));
  const double carried = r.robot.number("carried_mass", 0.0, 1000.0);
  // The module hangs at the five-bar handle: a point mass there, part of distal link 1.
  PlanarBody& d = m.planar.distal[0];
  const double total = d.mass + carried;
  if (total > 0.0) {
    const Vector2 com = (d.mass * d.com + carried * m.planar.handle) / total;
    d.inertia_com = d.inertia_com + d.mass * (d.com - com).squaredNorm() +
                    carried * (m.planar.handle - com).squaredNorm();
    d.com = com;
    d.mass = total;
  }
  m.limits = stack_limits(m.planar.limits, m.vertical.limits);
  m.torque_constant = composite_detail::stack(m.planar.torque_constant, m.vertical.torque_constant);
  m.workspace_min = composite_detail::stack(m.planar.workspace_min, m.vertical.workspace_min);
  m.workspace_max = composite_detail::stack(m.planar.workspace_max, m.vertical.workspace_max);
  return m;
}

AnyRobot load_robot(const fs::path& yaml_file) {
  const RobotFile r = open_robot(yaml_file, nullptr);
  if (r.type == "five_bar") return load_five_bar(yaml_file);
  if (r.type == "screw_module") return load_screw_module(yaml_file);
  if (r.type == "cartesian_belt") return load_cartesian_belt(yaml_file);
  if (r.type == "rigid_handle") {
    r.robot.fail("type", "rigid_handle is the 6-D test body of the full-pose experiments (backdrive-experiments run "
                         "mic-pose; docs/robots/rigid_handle.md), not a robot the tools drive; load it with "
                         "load_model<RigidHandle>");
  }
  return load_manus_vertical(yaml_file);
}

fs::path find_robot_yaml(const std::string& name_or_path, const std::vector<fs::path>& dirs) {
  const bool is_path =
      name_or_path.find('/') != std::string::npos ||
      (name_or_path.size() > 5 && name_or_path.substr(name_or_path.size() - 5) == ".yaml");
  if (is_path) {
    std::error_code ec;
    if (!fs::exists(name_or_path, ec)) {
      throw ConfigError(name_or_path, "(file)", ec ? "cannot be opened: " + ec.message() : std::string("cannot be opened"));
    }
    return name_or_path;
  }
  std::string searched;
  for (const auto& d : dirs) {
    const fs::path p = d / (name_or_path + ".yaml");
    std::error_code ec;
    if (fs::exists(p, ec)) return p;
    searched += (searched.empty() ? "" : ", ") + d.string();
  }
  throw ConfigError(name_or_path + ".yaml", "robot",
                    "no robot named '" + name_or_path +
                        "' (searched: " + (searched.empty() ? "nothing" : searched) + ")");
}

}  // namespace backdrive::robots
