// The planar five-bar linkage (include/backdrive/robots/five_bar.hpp) and its
// combined terms, ModelTerms<FiveBar> (model_terms.hpp). Compiled once into
// libbackdrive rather than inline in every translation unit that includes the
// headers (compile time: docs/architecture.md, "Compiled once"). ModelTerms is
// here, not in a file of its own, so that GCC inlines the parallelogram's closed
// forms into it as it did when all of them were in the headers (the plant calls
// it forty times per simulated millisecond).

#include "backdrive/robots/five_bar.hpp"
#include "backdrive/robots/model_terms.hpp"

#include <algorithm>
#include <cmath>

namespace backdrive::robots {
namespace five_bar_detail {

Matrix2 regularised_inverse(const Matrix2& k, double scale) noexcept {
  const double det = k(0, 0) * k(1, 1) - k(0, 1) * k(1, 0);
  const double mu = 1e-9 * scale;
  Matrix2 adj;
  adj << k(1, 1), -k(0, 1), -k(1, 0), k(0, 0);
  return adj * (det / (det * det + mu * mu));
}

Pose pose(const FiveBar& m, const Vector2& q) noexcept {
  using namespace planar;
  Pose p;
  p.theta = q + m.proximal_offset;
  for (int i = 0; i < 2; ++i) {
    p.elbow[static_cast<std::size_t>(i)] =
        m.base[static_cast<std::size_t>(i)] + m.proximal_length[i] * unit(p.theta[i]);
  }
  if (m.loop == FiveBarLoop::kParallelogram) {
    p.phi << p.theta[1], p.theta[0];
    p.closure = p.elbow[0] + m.distal_length[0] * unit(p.phi[0]);
    p.dphi_dq << 0.0, 1.0, 1.0, 0.0;
    return p;
  }
  const auto c =
      intersect_circles(p.elbow[0], m.distal_length[0], p.elbow[1], m.distal_length[1], m.assembly);
  p.closed = c.ok;
  p.closure = c.point;
  p.phi << angle_of(c.point - p.elbow[0]), angle_of(c.point - p.elbow[1]);
  p.loop_sin = std::sin(p.phi[1] - p.phi[0]);
  Matrix2 k;
  k.col(0) = m.distal_length[0] * perp(unit(p.phi[0]));
  k.col(1) = -m.distal_length[1] * perp(unit(p.phi[1]));
  Matrix2 r;
  r.col(0) = -m.proximal_length[0] * perp(unit(p.theta[0]));
  r.col(1) = m.proximal_length[1] * perp(unit(p.theta[1]));
  p.k_inverse = regularised_inverse(k, m.distal_length[0] * m.distal_length[1]);
  p.dphi_dq = p.k_inverse * r;
  return p;
}

Matrix2 dphi_dq_dot(const FiveBar& m, const Pose& p, const Vector2& qd) noexcept {
  using namespace planar;
  if (m.loop == FiveBarLoop::kParallelogram) return Matrix2::Zero();
  const Vector2 phid = p.dphi_dq * qd;
  Matrix2 k_dot;
  k_dot.col(0) = -m.distal_length[0] * phid[0] * unit(p.phi[0]);
  k_dot.col(1) = m.distal_length[1] * phid[1] * unit(p.phi[1]);
  Matrix2 r_dot;
  r_dot.col(0) = m.proximal_length[0] * qd[0] * unit(p.theta[0]);
  r_dot.col(1) = -m.proximal_length[1] * qd[1] * unit(p.theta[1]);
  return p.k_inverse * (r_dot - k_dot * p.dphi_dq);
}

PointKinematics point_kinematics(const FiveBar& m, const Pose& p, int link,
                                 const Vector2& local, const Vector2& qd,
                                 const Matrix2& a_dot) noexcept {
  using namespace planar;
  Vector2 origin = Vector2::Zero();
  double psi = 0.0;
  Matrix2 jo = Matrix2::Zero();
  Matrix2 jo_dot = Matrix2::Zero();
  PointKinematics k;
  switch (link) {
    case 0:
    case 1: {
      const auto i = static_cast<std::size_t>(link);
      origin = m.base[i];
      psi = p.theta[link];
      k.jpsi[link] = 1.0;
      break;
    }
    default: {
      const int i = link - 2;
      const auto si = static_cast<std::size_t>(i);
      origin = p.elbow[si];
      psi = p.phi[i];
      jo.col(i) = m.proximal_length[i] * perp(unit(p.theta[i]));
      jo_dot.col(i) = -m.proximal_length[i] * qd[i] * unit(p.theta[i]);
      k.jpsi = p.dphi_dq.row(i);
      k.jpsi_dot = a_dot.row(i);
      break;
    }
  }
  const Vector2 r = rotate(psi, local);
  const double psid = (k.jpsi * qd).value();
  k.position = origin + r;
  k.jp = jo + perp(r) * k.jpsi;
  k.jp_dot = jo_dot + perp(r) * k.jpsi_dot - r * (psid * k.jpsi);
  return k;
}

const PlanarBody& body(const FiveBar& m, int link) noexcept {
  return link < 2 ? m.proximal[static_cast<std::size_t>(link)]
                  : m.distal[static_cast<std::size_t>(link - 2)];
}

double sigma_min(const Matrix2& j) noexcept {
  const double f = j.squaredNorm();
  const double det = std::abs(j(0, 0) * j(1, 1) - j(0, 1) * j(1, 0));
  const double disc = std::max(f * f - 4.0 * det * det, 0.0);
  const double smax = std::sqrt(0.5 * (f + std::sqrt(disc)));
  return smax > 0.0 ? det / smax : 0.0;
}

ParallelogramInertia parallelogram_inertia(const FiveBar& m) noexcept {
  const PlanarBody& d0 = m.distal[0];
  const PlanarBody& d1 = m.distal[1];
  const double a0 = m.proximal_length[0], a1 = m.proximal_length[1];
  return {m.rotor_inertia[0] + m.proximal[0].inertia_origin() + d0.mass * a0 * a0 + d1.inertia_origin(),
          m.rotor_inertia[1] + m.proximal[1].inertia_origin() + d1.mass * a1 * a1 + d0.inertia_origin(),
          d0.mass * a0 * d0.com.x() + d1.mass * a1 * d1.com.x(), d1.mass * a1 * d1.com.y() - d0.mass * a0 * d0.com.y()};
}

Matrix2 parallelogram_mass(const ParallelogramInertia& k, double cd, double sd) noexcept {
  const double b12 = k.big_a * cd + k.big_s * sd;
  Matrix2 b;
  b << k.b11, b12, b12, k.b22;
  return b;
}

Vector2 parallelogram_gravity(const FiveBar& m, double c1, double s1, double c2, double s2) noexcept {
  if (m.gravity_world.isZero(0.0)) return Vector2::Zero();
  const PlanarBody& d0 = m.distal[0];
  const PlanarBody& d1 = m.distal[1];
  const Vector2 m1 = m.proximal[0].mass * m.proximal[0].com + Vector2(d0.mass * m.proximal_length[0], 0.0) +
                     d1.mass * d1.com;
  const Vector2 m2 = m.proximal[1].mass * m.proximal[1].com + Vector2(d1.mass * m.proximal_length[1], 0.0) +
                     d0.mass * d0.com;
  // (R_i M_i)⊥ = (−(s M_x + c M_y), c M_x − s M_y)
  const Vector2 r1(-(s1 * m1.x() + c1 * m1.y()), c1 * m1.x() - s1 * m1.y());
  const Vector2 r2(-(s2 * m2.x() + c2 * m2.y()), c2 * m2.x() - s2 * m2.y());
  return {-m.gravity_world.dot(r1), -m.gravity_world.dot(r2)};
}

void parallelogram_handle(const FiveBar& m, double c1, double s1, double c2, double s2, Vector2* position,
                          Matrix2* jacobian) noexcept {
  // Scalars throughout: a Vector2 assembled from two scalar stores and read
  // back as one SSE packet stalls the store-to-load forwarding (docs/performance.md).
  const double a0 = m.proximal_length[0];
  const double hx = m.handle.x(), hy = m.handle.y();
  const double rhx = c2 * hx - s2 * hy, rhy = s2 * hx + c2 * hy;  // R₂h
  if (position != nullptr) {
    (*position)[0] = m.base[0].x() + a0 * c1 + rhx;
    (*position)[1] = m.base[0].y() + a0 * s1 + rhy;
  }
  if (jacobian != nullptr) {
    (*jacobian)(0, 0) = -a0 * s1;
    (*jacobian)(0, 1) = -rhy;
    (*jacobian)(1, 0) = a0 * c1;
    (*jacobian)(1, 1) = rhx;
  }
}

JointTrig joint_trig(const FiveBar& m, const Vector2& q) noexcept {
  const Vector2 theta = q + m.proximal_offset;
  return {q, std::cos(theta[0]), std::sin(theta[0]), std::cos(theta[1]), std::sin(theta[1])};
}

void turn_by(double c0, double s0, double alpha_plus_d, double d, double* c, double* s) noexcept {
  if (!(std::abs(d) <= 0.01)) {
    *c = std::cos(alpha_plus_d);
    *s = std::sin(alpha_plus_d);
    return;
  }
  // Horner forms with the factorials' reciprocals (multiplications: no division on this path)
  constexpr double k3 = 1.0 / 6.0, k5 = 1.0 / 120.0, k7 = 1.0 / 5040.0;
  constexpr double k2 = 0.5, k4 = 1.0 / 24.0, k6 = 1.0 / 720.0, k8 = 1.0 / 40320.0;
  const double d2 = d * d;
  const double sd = d * (1.0 - d2 * (k3 - d2 * (k5 - d2 * k7)));
  const double cd_minus_1 = -d2 * (k2 - d2 * (k4 - d2 * (k6 - d2 * k8)));
  *c = c0 + (c0 * cd_minus_1 - s0 * sd);
  *s = s0 + (s0 * cd_minus_1 + c0 * sd);
}

JointTrig joint_trig_near(const FiveBar& m, const JointTrig& near, const Vector2& q) noexcept {
  // At the anchor's own pose (an RK4 substep's first stage, the handle at the
  // substep's start) the turn by zero is exact: the anchor's values as they are.
  if (q[0] == near.q[0] && q[1] == near.q[1]) return near;
  JointTrig t;
  t.q = q;
  turn_by(near.c1, near.s1, q[0] + m.proximal_offset[0], q[0] - near.q[0], &t.c1, &t.s1);
  turn_by(near.c2, near.s2, q[1] + m.proximal_offset[1], q[1] - near.q[1], &t.c2, &t.s2);
  return t;
}

ParallelogramTerms parallelogram_terms(const FiveBar& m, const JointTrig& trig,
                                       const ParallelogramInertia& k) noexcept {
  const double c1 = trig.c1, s1 = trig.s1, c2 = trig.c2, s2 = trig.s2;
  ParallelogramTerms t;
  parallelogram_handle(m, c1, s1, c2, s2, &t.position, &t.jacobian);
  // cos δ, sin δ from the two angles' (no third trigonometric call)
  const double cd = c2 * c1 + s2 * s1, sd = s2 * c1 - c2 * s1;
  t.mass_matrix = parallelogram_mass(k, cd, sd);
  t.b12_prime = k.big_s * cd - k.big_a * sd;
  t.gravity = parallelogram_gravity(m, c1, s1, c2, s2);
  return t;
}

ParallelogramTerms parallelogram_terms(const FiveBar& m, const Vector2& q) noexcept {
  return parallelogram_terms(m, joint_trig(m, q), parallelogram_inertia(m));
}

double parallelogram_b12_prime(const FiveBar& m, const Vector2& q) noexcept {
  const double delta = q[1] + m.proximal_offset[1] - q[0] - m.proximal_offset[0];
  const ParallelogramInertia k = parallelogram_inertia(m);
  return k.big_s * std::cos(delta) - k.big_a * std::sin(delta);
}

void parallelogram_kinematics(const FiveBar& m, const Vector2& q, Vector2* position, Matrix2* jacobian) noexcept {
  const Vector2 theta = q + m.proximal_offset;
  const double c1 = std::cos(theta[0]), s1 = std::sin(theta[0]);
  const double c2 = std::cos(theta[1]), s2 = std::sin(theta[1]);
  parallelogram_handle(m, c1, s1, c2, s2, position, jacobian);
}

}  // namespace five_bar_detail

Vector2 forward_kinematics(const FiveBar& m, const Vector2& q) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) {
    Vector2 x;
    five_bar_detail::parallelogram_kinematics(m, q, &x, nullptr);
    return x;
  }
  const auto p = five_bar_detail::pose(m, q);
  return p.elbow[0] + planar::rotate(p.phi[0], m.handle);
}

Matrix2 jacobian(const FiveBar& m, const Vector2& q) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) {
    Matrix2 j;
    five_bar_detail::parallelogram_kinematics(m, q, nullptr, &j);
    return j;
  }
  const auto p = five_bar_detail::pose(m, q);
  return five_bar_detail::point_kinematics(m, p, 2, m.handle, Vector2::Zero(), Matrix2::Zero()).jp;
}

Matrix2 jacobian_dot(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) {
    const Vector2 theta = q + m.proximal_offset;
    const Vector2 rh = planar::rotate(theta[1], m.handle);
    Matrix2 jd;
    jd.col(0) = -m.proximal_length[0] * qd[0] * planar::unit(theta[0]);
    jd.col(1) = -qd[1] * rh;
    return jd;
  }
  const auto p = five_bar_detail::pose(m, q);
  const Matrix2 a_dot = five_bar_detail::dphi_dq_dot(m, p, qd);
  return five_bar_detail::point_kinematics(m, p, 2, m.handle, qd, a_dot).jp_dot;
}

Matrix2 mass_matrix(const FiveBar& m, const Vector2& q) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) {
    const double delta = q[1] + m.proximal_offset[1] - q[0] - m.proximal_offset[0];
    return five_bar_detail::parallelogram_mass(five_bar_detail::parallelogram_inertia(m), std::cos(delta),
                                               std::sin(delta));
  }
  return five_bar_detail::mass_matrix_by_links(m, q);
}

Matrix2 coriolis_matrix(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) {
    const double bp = five_bar_detail::parallelogram_b12_prime(m, q);
    Matrix2 c;
    c << 0.0, bp * qd[1], -bp * qd[0], 0.0;
    return c;
  }
  return five_bar_detail::coriolis_matrix_by_links(m, q, qd);
}

Vector2 coriolis(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) {
    const double bp = five_bar_detail::parallelogram_b12_prime(m, q);
    return {bp * qd[1] * qd[1], -bp * qd[0] * qd[0]};
  }
  return five_bar_detail::coriolis_matrix_by_links(m, q, qd) * qd;
}

Vector2 gravity(const FiveBar& m, const Vector2& q) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) {
    if (m.gravity_world.isZero(0.0)) return Vector2::Zero();
    const Vector2 theta = q + m.proximal_offset;
    return five_bar_detail::parallelogram_gravity(m, std::cos(theta[0]), std::sin(theta[0]), std::cos(theta[1]),
                                                  std::sin(theta[1]));
  }
  return five_bar_detail::gravity_by_links(m, q);
}

Matrix2 five_bar_detail::mass_matrix_by_links(const FiveBar& m, const Vector2& q) noexcept {
  const auto p = five_bar_detail::pose(m, q);
  Matrix2 b = m.rotor_inertia.asDiagonal();
  for (int link = 0; link < 4; ++link) {
    const PlanarBody& bd = five_bar_detail::body(m, link);
    const auto k =
        five_bar_detail::point_kinematics(m, p, link, bd.com, Vector2::Zero(), Matrix2::Zero());
    b.noalias() += bd.mass * k.jp.transpose() * k.jp;
    b.noalias() += bd.inertia_com * k.jpsi.transpose() * k.jpsi;
  }
  return b;
}

Matrix2 five_bar_detail::coriolis_matrix_by_links(const FiveBar& m, const Vector2& q,
                                                  const Vector2& qd) noexcept {
  const auto p = five_bar_detail::pose(m, q);
  const Matrix2 a_dot = five_bar_detail::dphi_dq_dot(m, p, qd);
  Matrix2 c = Matrix2::Zero();
  for (int link = 0; link < 4; ++link) {
    const PlanarBody& bd = five_bar_detail::body(m, link);
    const auto k = five_bar_detail::point_kinematics(m, p, link, bd.com, qd, a_dot);
    c.noalias() += bd.mass * k.jp.transpose() * k.jp_dot;
    c.noalias() += bd.inertia_com * k.jpsi.transpose() * k.jpsi_dot;
  }
  return c;
}

Vector2 five_bar_detail::gravity_by_links(const FiveBar& m, const Vector2& q) noexcept {
  Vector2 g = Vector2::Zero();
  if (m.gravity_world.isZero(0.0)) return g;
  const auto p = five_bar_detail::pose(m, q);
  for (int link = 0; link < 4; ++link) {
    const PlanarBody& bd = five_bar_detail::body(m, link);
    const auto k =
        five_bar_detail::point_kinematics(m, p, link, bd.com, Vector2::Zero(), Matrix2::Zero());
    g.noalias() -= bd.mass * k.jp.transpose() * m.gravity_world;
  }
  return g;
}

double potential_energy(const FiveBar& m, const Vector2& q) noexcept {
  if (m.gravity_world.isZero(0.0)) return 0.0;
  const auto p = five_bar_detail::pose(m, q);
  double v = 0.0;
  for (int link = 0; link < 4; ++link) {
    const PlanarBody& bd = five_bar_detail::body(m, link);
    const auto k =
        five_bar_detail::point_kinematics(m, p, link, bd.com, Vector2::Zero(), Matrix2::Zero());
    v -= bd.mass * m.gravity_world.dot(k.position);
  }
  return v;
}

Vector2 friction(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept {
  return {m.joint_friction[0].force(q[0], qd[0]), m.joint_friction[1].force(q[1], qd[1])};
}

SingularityInfo singularity(const FiveBar& m, const Vector2& q) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) {  // always closed; only the first kind
    SingularityInfo s;
    s.measure = five_bar_detail::sigma_min(jacobian(m, q));
    s.singular = !(s.measure >= m.singular_sigma_min);
    return s;
  }
  const auto p = five_bar_detail::pose(m, q);
  const Matrix2 j =
      five_bar_detail::point_kinematics(m, p, 2, m.handle, Vector2::Zero(), Matrix2::Zero()).jp;
  SingularityInfo s;
  s.measure = p.closed ? five_bar_detail::sigma_min(j) : 0.0;
  s.singular =
      !p.closed || !(s.measure >= m.singular_sigma_min) ||
      (m.loop == FiveBarLoop::kGeneral && !(std::abs(p.loop_sin) >= m.singular_loop_sin_min));
  return s;
}

IkResult<2> inverse_kinematics(const FiveBar& m, const Vector2& x) noexcept {
  using namespace planar;
  const auto p1 =
      intersect_circles(m.base[0], m.proximal_length[0], x, m.handle.norm(), m.ik_branch[0]);
  const double phi1 = angle_of(x - p1.point) - angle_of(m.handle);
  bool ok = p1.ok;
  Vector2 theta;
  theta[0] = angle_of(p1.point - m.base[0]);
  if (m.loop == FiveBarLoop::kParallelogram) {
    theta[1] = phi1;
  } else {
    const Vector2 c = p1.point + m.distal_length[0] * unit(phi1);
    const auto p2 =
        intersect_circles(m.base[1], m.proximal_length[1], c, m.distal_length[1], m.ik_branch[1]);
    ok = ok && p2.ok;
    theta[1] = angle_of(p2.point - m.base[1]);
  }
  IkResult<2> r;
  for (int i = 0; i < 2; ++i) {
    const bool bounded = std::abs(m.limits.q_min[i]) < 1e8 && std::abs(m.limits.q_max[i]) < 1e8;
    const double centre = bounded ? 0.5 * (m.limits.q_min[i] + m.limits.q_max[i]) : 0.0;
    r.q[i] = wrap_near(theta[i] - m.proximal_offset[i], centre);
  }
  if (ok && m.loop == FiveBarLoop::kGeneral) {
    // The FK assembly branch must reproduce x from these angles.
    const double scale = m.proximal_length.sum() + m.distal_length.sum();
    ok = (forward_kinematics(m, r.q) - x).norm() <= 1e-9 * scale;
  }
  if (m.loop == FiveBarLoop::kParallelogram) {
    // J = [(P₁ − B₁)⊥, (H − P₁)⊥] from the construction itself (no trigonometry):
    // a₁e₁ = P₁ − B₁ and R₂h = H − P₁ when the handle is reached.
    Matrix2 j;
    j.col(0) = perp(p1.point - m.base[0]);
    j.col(1) = perp(x - p1.point);
    r.ok = ok && five_bar_detail::sigma_min(j) >= m.singular_sigma_min;
    return r;
  }
  r.ok = ok && !singularity(m, r.q).singular;
  return r;
}

// --- ModelTerms<FiveBar> (model_terms.hpp)

ModelTerms<FiveBar>::Anchor ModelTerms<FiveBar>::anchor(const FiveBar& m, const Vector2& q) noexcept {
  if (m.loop != FiveBarLoop::kParallelogram) return Anchor{five_bar_detail::JointTrig{q}};
  return {five_bar_detail::joint_trig(m, q), five_bar_detail::parallelogram_inertia(m)};
}

ModelTerms<FiveBar>::Anchor ModelTerms<FiveBar>::anchor(const FiveBar& m, const Vector2& q,
                                                     const Anchor& near) noexcept {
  if (m.loop != FiveBarLoop::kParallelogram) return Anchor{five_bar_detail::JointTrig{q}};
  return {five_bar_detail::joint_trig_near(m, near.trig, q), near.inertia};
}

HandleKinematics<2, 2> ModelTerms<FiveBar>::kinematics(const FiveBar& m, const Vector2& q, const Anchor& a) noexcept {
  if (m.loop != FiveBarLoop::kParallelogram) return kinematics(m, q);
  const five_bar_detail::JointTrig t = five_bar_detail::joint_trig_near(m, a.trig, q);
  HandleKinematics<2, 2> k;
  five_bar_detail::parallelogram_handle(m, t.c1, t.s1, t.c2, t.s2, &k.position, &k.jacobian);
  return k;
}

DynamicsTerms<2, 2> ModelTerms<FiveBar>::compute(const FiveBar& m, const Vector2& q, const Vector2& qd,
                                                 const Anchor& a) noexcept {
  if (m.loop != FiveBarLoop::kParallelogram) return compute(m, q, qd);
  return parallelogram(
      m, five_bar_detail::parallelogram_terms(m, five_bar_detail::joint_trig_near(m, a.trig, q), a.inertia), qd);
}

DynamicsTerms<2, 2> ModelTerms<FiveBar>::compute(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) return parallelogram(m, q, qd);
  namespace fb = five_bar_detail;
  const fb::Pose p = fb::pose(m, q);
  const Matrix2 a_dot = fb::dphi_dq_dot(m, p, qd);
  const bool has_gravity = !m.gravity_world.isZero(0.0);
  Matrix2 b = m.rotor_inertia.asDiagonal();
  Matrix2 c = Matrix2::Zero();
  Vector2 g = Vector2::Zero();
  for (int link = 0; link < 4; ++link) {
    const PlanarBody& bd = fb::body(m, link);
    // jp and jpsi do not depend on q̇: the same as mass_matrix's (q̇ = 0) pass
    const fb::PointKinematics k = fb::point_kinematics(m, p, link, bd.com, qd, a_dot);
    accumulate(bd, k.jp, k.jpsi, k.jp_dot, k.jpsi_dot, m.gravity_world, has_gravity, b, c, g);
  }
  const fb::PointKinematics h = fb::point_kinematics(m, p, 2, m.handle, Vector2::Zero(), Matrix2::Zero());
  return finish(b, c, g, qd, h.jp, h.position);
}

HandleKinematics<2, 2> ModelTerms<FiveBar>::kinematics(const FiveBar& m, const Vector2& q) noexcept {
  if (m.loop == FiveBarLoop::kParallelogram) {
    HandleKinematics<2, 2> k;
    five_bar_detail::parallelogram_kinematics(m, q, &k.position, &k.jacobian);
    return k;
  }
  namespace fb = five_bar_detail;
  const fb::Pose p = fb::pose(m, q);
  const fb::PointKinematics h = fb::point_kinematics(m, p, 2, m.handle, Vector2::Zero(), Matrix2::Zero());
  return {h.position, h.jp};
}

void ModelTerms<FiveBar>::accumulate(const PlanarBody& bd, const Matrix2& jp, const RowVector2& jpsi,
                                     const Matrix2& jp_dot, const RowVector2& jpsi_dot, const Vector2& gravity_world,
                                     bool has_gravity, Matrix2& b, Matrix2& c, Vector2& g) noexcept {
  b.noalias() += bd.mass * jp.transpose() * jp;
  b.noalias() += bd.inertia_com * jpsi.transpose() * jpsi;
  c.noalias() += bd.mass * jp.transpose() * jp_dot;
  c.noalias() += bd.inertia_com * jpsi.transpose() * jpsi_dot;
  if (has_gravity) g.noalias() -= bd.mass * jp.transpose() * gravity_world;
}

DynamicsTerms<2, 2> ModelTerms<FiveBar>::finish(const Matrix2& b, const Matrix2& c, const Vector2& g, const Vector2& qd,
                                                const Matrix2& jacobian, const Vector2& position) noexcept {
  DynamicsTerms<2, 2> t;
  t.mass_matrix = b;
  t.coriolis = c * qd;
  t.gravity = g;
  t.jacobian = jacobian;
  t.position = position;
  return t;
}

DynamicsTerms<2, 2> ModelTerms<FiveBar>::parallelogram(const FiveBar& m, const Vector2& q, const Vector2& qd) noexcept {
  return parallelogram(m, five_bar_detail::parallelogram_terms(m, q), qd);
}

DynamicsTerms<2, 2> ModelTerms<FiveBar>::parallelogram(const FiveBar&, const five_bar_detail::ParallelogramTerms& p,
                                                       const Vector2& qd) noexcept {
  DynamicsTerms<2, 2> t;
  t.mass_matrix = p.mass_matrix;
  t.coriolis << p.b12_prime * qd[1] * qd[1], -p.b12_prime * qd[0] * qd[0];
  t.gravity = p.gravity;
  t.jacobian = p.jacobian;
  t.position = p.position;
  return t;
}

}  // namespace backdrive::robots
