#pragma once
// backdrive's robots as orocos-kdl chains, for the side-by-side benchmark and
// its agreement test (docs/performance.md).
//
// KDL solves open serial chains. Each robot becomes one or more chains whose
// joint coordinates are an affine map of backdrive's, θ_chain = T·q + offset:
//   - MIT-MANUS (the coaxial parallelogram five-bar): two open chains, upper arm
//     then forearm (angles θ₁, φ₁ − θ₁ with φ₁ = θ₂) and crank then connecting
//     rod (θ₂, φ₂ − θ₂ with φ₂ = θ₁); the handle is the forearm chain's tip;
//   - the vertical module: one prismatic chain in z = z_offset + r·q;
//   - CBM-Motus: the x bar and the y bar each a one-joint prismatic chain (the
//     bars move independently, 004 eq. (6)); the handle is x then y;
//   - MIT-MANUS with the vertical module: the planar chains and the screw.
// Summed after the change of coordinates, with T constant:
//   B = Σ Tᵀ M_c T + diag(rotor),  C·q̇ = Σ Tᵀ c_c(θ, T q̇),  g = Σ Tᵀ g_c,
//   J = J_handle-chain(rows) · T.
// Rotor (and reflected shaft) inertia is added as a diagonal: KDL's chain
// inertia solver has no rotor term. KDL has no friction model; friction is not
// compared. A segment's inertia is given in its tip frame (KDL's convention).

#include "backdrive/robots/robots.hpp"

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>

#include <array>
#include <memory>
#include <stdexcept>
#include <vector>

namespace backdrive::bench {

/// One open chain and the map from backdrive's joints to its joints.
struct KdlPart {
  KDL::Chain chain;
  Eigen::MatrixXd map;     // T: chain joints × Dof
  Eigen::VectorXd offset;  // chain joints
};

template <int Dof, int Task>
class KdlModel {
 public:
  using Part = KdlPart;

  KdlModel(std::vector<Part> dynamics, Part handle, std::array<int, Task> handle_rows, const Vector<Dof>& rotor,
           const Vector3& gravity)
      : handle_(std::make_unique<Part>(std::move(handle))), rows_(handle_rows), rotor_(rotor) {
    // KDL's solvers keep a reference to their chain: every chain lives on the
    // heap, at an address that does not move with the model.
    for (auto& p : dynamics) {
      auto s = std::make_unique<Solver>();
      s->part = std::move(p);
      const unsigned n = s->part.chain.getNrOfJoints();
      s->dyn = std::make_unique<KDL::ChainDynParam>(s->part.chain, KDL::Vector(gravity.x(), gravity.y(), gravity.z()));
      s->theta = KDL::JntArray(n);
      s->theta_dot = KDL::JntArray(n);
      s->out = KDL::JntArray(n);
      s->inertia = KDL::JntSpaceInertiaMatrix(n);
      parts_.push_back(std::move(s));
    }
    const unsigned nh = handle_->chain.getNrOfJoints();
    jac_solver_ = std::make_unique<KDL::ChainJntToJacSolver>(handle_->chain);
    fk_solver_ = std::make_unique<KDL::ChainFkSolverPos_recursive>(handle_->chain);
    handle_theta_ = KDL::JntArray(nh);
    handle_jac_ = KDL::Jacobian(nh);
  }

  Matrix<Dof> mass_matrix(const Vector<Dof>& q) {
    Matrix<Dof> b = rotor_.asDiagonal();
    for (auto& sp : parts_) {
      Solver& s = *sp;
      to_chain(s.part, q, s.theta);
      s.dyn->JntToMass(s.theta, s.inertia);
      b.noalias() += s.part.map.transpose() * s.inertia.data * s.part.map;
    }
    return b;
  }
  Vector<Dof> coriolis(const Vector<Dof>& q, const Vector<Dof>& qd) {
    Vector<Dof> c = Vector<Dof>::Zero();
    for (auto& sp : parts_) {
      Solver& s = *sp;
      to_chain(s.part, q, s.theta);
      s.theta_dot.data = s.part.map * qd;
      s.dyn->JntToCoriolis(s.theta, s.theta_dot, s.out);
      c.noalias() += s.part.map.transpose() * s.out.data;
    }
    return c;
  }
  Vector<Dof> gravity(const Vector<Dof>& q) {
    Vector<Dof> g = Vector<Dof>::Zero();
    for (auto& sp : parts_) {
      Solver& s = *sp;
      to_chain(s.part, q, s.theta);
      s.dyn->JntToGravity(s.theta, s.out);
      g.noalias() += s.part.map.transpose() * s.out.data;
    }
    return g;
  }
  Matrix<Task, Dof> jacobian(const Vector<Dof>& q) {
    to_chain(*handle_, q, handle_theta_);
    jac_solver_->JntToJac(handle_theta_, handle_jac_);
    Matrix<Task, Dof> j;
    for (int r = 0; r < Task; ++r) {
      j.row(r) = handle_jac_.data.row(rows_[static_cast<std::size_t>(r)]) * handle_->map;
    }
    return j;
  }
  Vector<Task> forward_kinematics(const Vector<Dof>& q) {
    to_chain(*handle_, q, handle_theta_);
    KDL::Frame f;
    fk_solver_->JntToCart(handle_theta_, f);
    Vector<Task> x;
    for (int r = 0; r < Task; ++r) x[r] = f.p(static_cast<unsigned>(rows_[static_cast<std::size_t>(r)]));
    return x;
  }

 private:
  struct Solver {
    Part part;
    std::unique_ptr<KDL::ChainDynParam> dyn;
    KDL::JntArray theta, theta_dot, out;
    KDL::JntSpaceInertiaMatrix inertia;
  };
  static void to_chain(const Part& p, const Vector<Dof>& q, KDL::JntArray& theta) {
    theta.data.noalias() = p.map * q;
    theta.data += p.offset;
  }

  std::vector<std::unique_ptr<Solver>> parts_;
  std::unique_ptr<Part> handle_;
  std::array<int, Task> rows_;
  Vector<Dof> rotor_;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac_solver_;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk_solver_;
  KDL::JntArray handle_theta_;
  KDL::Jacobian handle_jac_;
};

namespace kdl_detail {

/// A planar body (mass, centre of mass in the link frame, inertia about it) in
/// the tip frame of a segment whose tip sits at `tip` in the link frame.
inline KDL::RigidBodyInertia planar_inertia(const robots::PlanarBody& b, const Vector2& tip) {
  return KDL::RigidBodyInertia(b.mass, KDL::Vector(b.com.x() - tip.x(), b.com.y() - tip.y(), 0.0),
                               KDL::RotationalInertia(0.0, 0.0, b.inertia_com));
}
inline KDL::Segment rot_z(const Vector2& tip, const robots::PlanarBody& body) {
  return KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame(KDL::Vector(tip.x(), tip.y(), 0.0)),
                      planar_inertia(body, tip));
}
inline KDL::Segment fixed_offset(const Vector2& p) {
  return KDL::Segment(KDL::Joint(KDL::Joint::None), KDL::Frame(KDL::Vector(p.x(), p.y(), 0.0)));
}

/// The parallelogram's two chains in the columns `c0`, `c0+1` of a Dof-wide map.
template <int Dof>
std::array<KdlPart, 3> five_bar_parts(const robots::FiveBar& m, int c0) {
  if (m.loop != robots::FiveBarLoop::kParallelogram) {
    throw std::invalid_argument("KDL comparison: only the parallelogram five-bar (MIT-MANUS) is an open-chain pair");
  }
  using Part = KdlPart;
  const Vector2 o = m.proximal_offset;
  auto arm = [&](int i) {
    // chain i: proximal link i (angle θ_i), then distal link i (angle φ_i = θ_(1−i)).
    Part p;
    if (!m.base[static_cast<std::size_t>(i)].isZero(0.0)) p.chain.addSegment(fixed_offset(m.base[static_cast<std::size_t>(i)]));
    const auto si = static_cast<std::size_t>(i);
    p.chain.addSegment(rot_z(Vector2(m.proximal_length[i], 0.0), m.proximal[si]));
    const Vector2 tip = i == 0 ? m.handle : Vector2(m.distal_length[1], 0.0);
    p.chain.addSegment(rot_z(tip, m.distal[si]));
    p.map = Eigen::MatrixXd::Zero(2, Dof);
    p.offset = Eigen::VectorXd::Zero(2);
    const int j = 1 - i;
    p.map(0, c0 + i) = 1.0;   // θ_i
    p.map(1, c0 + j) = 1.0;   // φ_i − θ_i = θ_j − θ_i
    p.map(1, c0 + i) = -1.0;
    p.offset << o[i], o[j] - o[i];
    return p;
  };
  return {arm(0), arm(1), arm(0)};  // [2]: the handle chain (forearm tip = handle)
}

}  // namespace kdl_detail

inline KdlModel<2, 2> make_kdl(const robots::FiveBar& m) {
  auto parts = kdl_detail::five_bar_parts<2>(m, 0);
  return {{parts[0], parts[1]}, parts[2], {0, 1}, m.rotor_inertia,
          Vector3(m.gravity_world.x(), m.gravity_world.y(), 0.0)};
}

inline KdlModel<1, 1> make_kdl(const robots::ScrewModule& m) {
  KdlModel<1, 1>::Part p;
  p.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::TransZ), KDL::Frame::Identity(),
                                  KDL::RigidBodyInertia(m.moving_mass)));
  p.map = Eigen::MatrixXd::Constant(1, 1, m.ratio());
  p.offset = Eigen::VectorXd::Constant(1, m.z_offset);
  return {{p}, p, {2}, Vector1(m.rotor_inertia), Vector3(0.0, 0.0, -m.gravity_accel)};
}

inline KdlModel<2, 2> make_kdl(const robots::CartesianBelt& m) {
  using Part = KdlModel<2, 2>::Part;
  auto bar = [&](int i) {
    Part p;
    p.chain.addSegment(KDL::Segment(KDL::Joint(i == 0 ? KDL::Joint::TransX : KDL::Joint::TransY),
                                    KDL::Frame::Identity(), KDL::RigidBodyInertia(m.translating_mass[i])));
    p.map = Eigen::MatrixXd::Zero(1, 2);
    p.map(0, i) = 1.0;
    p.offset = Eigen::VectorXd::Zero(1);
    return p;
  };
  Part handle;
  handle.chain.addSegment(kdl_detail::fixed_offset(m.origin));
  handle.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::TransX)));
  handle.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::TransY)));
  handle.map = Eigen::MatrixXd::Identity(2, 2);
  handle.offset = Eigen::VectorXd::Zero(2);
  const Vector2 rotor = m.shaft_inertia / (m.pulley_radius * m.pulley_radius);
  return {{bar(0), bar(1)}, handle, {0, 1}, rotor, Vector3(m.gravity_world.x(), m.gravity_world.y(), 0.0)};
}

inline KdlModel<3, 3> make_kdl(const robots::ManusVertical& m) {
  using Part = KdlModel<3, 3>::Part;
  const auto planar = kdl_detail::five_bar_parts<3>(m.planar, 0);
  Part screw;
  screw.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::TransZ), KDL::Frame::Identity(),
                                      KDL::RigidBodyInertia(m.vertical.moving_mass)));
  screw.map = Eigen::MatrixXd::Zero(1, 3);
  screw.map(0, 2) = m.vertical.ratio();
  screw.offset = Eigen::VectorXd::Constant(1, m.vertical.z_offset);
  // handle: the screw's z, then the forearm chain in the plane
  Part handle;
  handle.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::TransZ)));
  for (unsigned s = 0; s < planar[2].chain.getNrOfSegments(); ++s) handle.chain.addSegment(planar[2].chain.getSegment(s));
  handle.map = Eigen::MatrixXd::Zero(3, 3);
  handle.map.row(0) = screw.map.row(0);
  handle.map.bottomRows(2) = planar[2].map;
  handle.offset = Eigen::VectorXd::Zero(3);
  handle.offset << m.vertical.z_offset, planar[2].offset;
  const Vector3 rotor(m.planar.rotor_inertia.x(), m.planar.rotor_inertia.y(), m.vertical.rotor_inertia);
  return {{planar[0], planar[1], screw}, handle, {0, 1, 2}, rotor,
          Vector3(m.planar.gravity_world.x(), m.planar.gravity_world.y(), -m.vertical.gravity_accel)};
}

/// Largest absolute difference between backdrive's model and KDL's solvers
/// over the sample configurations, per quantity.
struct Disagreement {
  double position = 0.0, jacobian = 0.0, mass_matrix = 0.0, coriolis = 0.0, gravity = 0.0;
  double max() const noexcept { return std::max({position, jacobian, mass_matrix, coriolis, gravity}); }
};

template <RobotModel M, int D = M::kDof, int T = M::kTaskDim>
Disagreement disagreement(const M& m, KdlModel<D, T>& k, const std::vector<Vector<D>>& q,
                          const std::vector<Vector<D>>& qd) {
  Disagreement d;
  for (std::size_t i = 0; i < q.size(); ++i) {
    d.position = std::max(d.position, (forward_kinematics(m, q[i]) - k.forward_kinematics(q[i])).cwiseAbs().maxCoeff());
    d.jacobian = std::max(d.jacobian, (jacobian(m, q[i]) - k.jacobian(q[i])).cwiseAbs().maxCoeff());
    d.mass_matrix = std::max(d.mass_matrix, (mass_matrix(m, q[i]) - k.mass_matrix(q[i])).cwiseAbs().maxCoeff());
    d.coriolis = std::max(d.coriolis, (coriolis(m, q[i], qd[i]) - k.coriolis(q[i], qd[i])).cwiseAbs().maxCoeff());
    d.gravity = std::max(d.gravity, (gravity(m, q[i]) - k.gravity(q[i])).cwiseAbs().maxCoeff());
  }
  return d;
}

}  // namespace backdrive::bench
