#pragma once

// The inverse kinematics as it was before issue 30's second pass (commit
// 13faf89), kept verbatim as the oracle of opw_test.cc's bit-for-bit check:
// InverseKinematics must give exactly these bits on every pose. Test code
// only; nothing uses it outside tests/engine/kinematics.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "engine/core/errors.h"
#include "engine/kinematics/opw.h"

namespace utcell::kinematics::reference {
namespace internal {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;
// Below these the direction that defines q1 (wrist centre on the J1 axis) or q4
// (θ5 = 0 or π) is rounding noise, so the hint decides instead.
inline constexpr double kAxisTolMm = 1e-9;
inline constexpr double kWristTol = 1e-12;

inline double Select(bool c, double x, double y) {
  const std::uint64_t mask = -static_cast<std::uint64_t>(c);
  return std::bit_cast<double>((std::bit_cast<std::uint64_t>(x) & mask) |
                               (std::bit_cast<std::uint64_t>(y) & ~mask));
}

inline double NormalizeAngle(double a) {
  a = Select(a > kPi, a - kTwoPi, Select(a <= -kPi, a + kTwoPi, a));
  if (a > kPi || a <= -kPi) [[unlikely]] {
    a = std::remainder(a, kTwoPi);
    if (a <= -kPi) a += kTwoPi;
  }
  return a;
}

inline double ToModelJoint(const OpwModel& m, int i, double q) {
  return m.sign[i] * q + m.offset_rad[i];
}

inline void Theta6Arguments(const Eigen::Matrix3d& M, double c4, double s4,
                            double c5, double s5, double* y, double* x) {
  // A = Rz(θ4)ᵀ·M (rows 0, 1), N = Ry(θ5)ᵀ·A (the upper-left 2×2 block is
  // enough).
  const double a00 = c4 * M(0, 0) + s4 * M(1, 0);
  const double a01 = c4 * M(0, 1) + s4 * M(1, 1);
  const double a10 = -s4 * M(0, 0) + c4 * M(1, 0);
  const double a11 = -s4 * M(0, 1) + c4 * M(1, 1);
  const double n00 = c5 * a00 - s5 * M(2, 0);
  const double n01 = c5 * a01 - s5 * M(2, 1);
  *y = a10 - n01;
  *x = n00 + a11;
}

struct Forearm {
  double k;
  double psi3;
};

inline Forearm ForearmOf(const OpwModel& m) {
  struct Cache {
    bool set = false;
    std::uint64_t a2_bits = 0;
    std::uint64_t c3_bits = 0;
    Forearm forearm{0.0, 0.0};
  };
  thread_local Cache cache;
  const auto a2_bits = std::bit_cast<std::uint64_t>(m.a2_mm);
  const auto c3_bits = std::bit_cast<std::uint64_t>(m.c3_mm);
  if (!cache.set || cache.a2_bits != a2_bits || cache.c3_bits != c3_bits) {
    cache.forearm = {std::hypot(m.a2_mm, m.c3_mm),
                     std::atan2(m.a2_mm, m.c3_mm)};
    cache.a2_bits = a2_bits;
    cache.c3_bits = c3_bits;
    cache.set = true;
  }
  return cache.forearm;
}

inline double Atan2OfB(double b, double x) {
  if (b == 0.0 && !std::signbit(b) && !std::isnan(x)) {
    return std::signbit(x) ? kPi : 0.0;
  }
  return std::atan2(b, x);
}

}  // namespace internal

// The old InverseKinematics, bit for bit.
inline int InverseKinematics(const OpwModel& m, const Eigen::Isometry3d& X_BF,
                             IkSolutions* out, const Joints& hint) {
  using namespace internal;  // NOLINT(build/namespaces)
  if (!X_BF.matrix().allFinite()) {
    throw InvalidArgument("X_BF",
                          "InverseKinematics(" + m.name +
                              "): the flange pose has a non-finite entry");
  }
  // The libm calls (atan2, sincos, acos) are most of the time, and each one
  // waits for the arithmetic before it to finish (glibc sets the rounding mode
  // in each). So the arithmetic is done in a few stages, each as wide as it can
  // be, with the calls that need its results made back to back after it.
  const Eigen::Matrix3d R = X_BF.linear();
  const Eigen::Vector3d p_BWc = X_BF.translation() - m.c4_mm * R.col(2);

  const Forearm forearm = ForearmOf(m);
  const double k = forearm.k;
  const double psi3 = forearm.psi3;
  const double rho = std::sqrt(p_BWc.x() * p_BWc.x() + p_BWc.y() * p_BWc.y());
  const double b = m.b_mm;
  // The wrist centre must lie outside the cylinder of radius |b| about J1.
  const bool shoulder_ok = rho >= std::abs(b) - kReachToleranceMm;
  const double s = std::sqrt(std::max(0.0, (rho - b) * (rho + b)));
  const bool on_axis = rho < kAxisTolMm && std::abs(b) < kAxisTolMm;
  const double pz = p_BWc.z() - m.c1_mm;
  const double c2 = m.c2_mm;

  // Per shoulder: 0 front (x' = s), 1 back (x' = −s).
  double px[2], cos_beta[2], sin_beta[2];
  bool reach[2];
  for (int sh = 0; sh < 2; ++sh) {
    const double x = sh == 0 ? s : -s;
    px[sh] = (on_axis ? 0.0 : x) - m.a1_mm;
    const double d2 = px[sh] * px[sh] + pz * pz;
    const double d = std::sqrt(d2);
    reach[sh] = shoulder_ok && d <= c2 + k + kReachToleranceMm &&
                d >= std::abs(c2 - k) - kReachToleranceMm;
    cos_beta[sh] =
        std::clamp((d2 - c2 * c2 - k * k) / (2.0 * c2 * k), -1.0, 1.0);
    sin_beta[sh] = std::sqrt((1.0 - cos_beta[sh]) * (1.0 + cos_beta[sh]));
  }
  const double phi = std::atan2(p_BWc.y(), p_BWc.x());
  double atan_b[2] = {0.0, 0.0}, phi2[2], beta[2], lean[2];
  for (int sh = 0; sh < 2; ++sh) phi2[sh] = std::atan2(px[sh], pz);
  if (!on_axis) {
    for (int sh = 0; sh < 2; ++sh) atan_b[sh] = Atan2OfB(b, sh == 0 ? s : -s);
  }
  for (int sh = 0; sh < 2; ++sh) beta[sh] = std::acos(cos_beta[sh]);
  // atan2 is odd in its first argument, so the elbow's two signs share it.
  for (int sh = 0; sh < 2; ++sh) {
    lean[sh] = std::atan2(k * sin_beta[sh], c2 + k * cos_beta[sh]);
  }

  double t1[2], c1[2], s1[2];
  for (int sh = 0; sh < 2; ++sh) {
    t1[sh] = on_axis ? ToModelJoint(m, 0, hint[0]) + (sh == 0 ? 0.0 : kPi)
                     : phi - atan_b[sh];
  }
  // Per shoulder/elbow branch e = 2·shoulder + elbow (up = 0).
  double t2[4], t3[4], t23[4], c23[4], s23[4];
  for (int e = 0; e < 4; ++e) {
    const int sh = e >> 1;
    // Up is θ3 + ψ3 ≥ 0 in front and mirrored behind (see Elbow).
    const bool positive = (e & 1) == sh;
    t3[e] = (positive ? beta[sh] : -beta[sh]) - psi3;
    t2[e] = positive ? phi2[sh] - lean[sh] : phi2[sh] + lean[sh];
    t23[e] = t2[e] + t3[e];
  }
  for (int sh = 0; sh < 2; ++sh) {
    c1[sh] = std::cos(t1[sh]);
    s1[sh] = std::sin(t1[sh]);
  }
  for (int e = 0; e < 4; ++e) {
    c23[e] = std::cos(t23[e]);
    s23[e] = std::sin(t23[e]);
  }

  // The wrist: M = R_cᵀ·R with R_c = Rz(θ1)·Ry(θ23), each entry summed in the
  // order of Eigen's product; then what θ4, θ5 and θ6 are the angles of
  // (WristFromAlong, Theta6), so that the twelve atan2 come after it at once.
  Eigen::Matrix3d M[4];
  double t4[4], t5[4], t6[4], c4[4], s4[4], along[4], y6[4], x6[4];
  bool wrist_singular[4];
  bool any_singular = false;
  for (int e = 0; e < 4; ++e) {
    const int sh = e >> 1;
    const double rc[3][3] = {{c1[sh] * c23[e], -s1[sh], c1[sh] * s23[e]},
                             {s1[sh] * c23[e], c1[sh], s1[sh] * s23[e]},
                             {-s23[e], 0.0, c23[e]}};
    Eigen::Matrix3d& Me = M[e];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        Me(i, j) =
            (rc[0][i] * R(0, j) + rc[1][i] * R(1, j)) + rc[2][i] * R(2, j);
      }
    }
    const double r = std::sqrt(Me(0, 2) * Me(0, 2) + Me(1, 2) * Me(1, 2));
    wrist_singular[e] = r <= kWristTol;
    any_singular |= wrist_singular[e];
    c4[e] = Me(0, 2) / r;
    s4[e] = Me(1, 2) / r;
    along[e] = r;
  }
  if (any_singular) [[unlikely]] {
    for (int e = 0; e < 4; ++e) {
      if (!wrist_singular[e]) continue;
      t4[e] = ToModelJoint(m, 3, hint[3]);
      c4[e] = std::cos(t4[e]);
      s4[e] = std::sin(t4[e]);
      along[e] = c4[e] * M[e](0, 2) + s4[e] * M[e](1, 2);
    }
  }
  for (int e = 0; e < 4; ++e) {
    const double m22 = M[e](2, 2);
    const double n = std::sqrt(along[e] * along[e] + m22 * m22);
    const double c5 = n > 0 ? m22 / n : 1.0;
    const double s5 = n > 0 ? along[e] / n : 0.0;
    Theta6Arguments(M[e], c4[e], s4[e], c5, s5, &y6[e], &x6[e]);
  }
  for (int e = 0; e < 4; ++e) {
    if (!wrist_singular[e]) t4[e] = std::atan2(M[e](1, 2), M[e](0, 2));
  }
  for (int e = 0; e < 4; ++e) t5[e] = std::atan2(along[e], M[e](2, 2));
  for (int e = 0; e < 4; ++e) t6[e] = std::atan2(y6[e], x6[e]);

  // The distinct joint values of the eight branches (q1 per shoulder, q2 and
  // q3 per shoulder/elbow, q4–q6 per branch), each mapped to the controller,
  // brought into (−π, π] and checked against the limits once.
  constexpr int kFirst[7] = {0, 2, 6, 10, 18, 26, 34};  // joint i: [i], [i+1]
  double raw[34];
  for (int sh = 0; sh < 2; ++sh) raw[sh] = t1[sh];
  for (int e = 0; e < 4; ++e) {
    raw[kFirst[1] + e] = t2[e];
    raw[kFirst[2] + e] = t3[e];
    // At the singularity both wrist branches coincide; keep q4 = hint in both.
    const bool flip = !wrist_singular[e];
    raw[kFirst[3] + 2 * e] = t4[e];
    raw[kFirst[3] + 2 * e + 1] = flip ? t4[e] + kPi : t4[e];
    raw[kFirst[4] + 2 * e] = t5[e];
    raw[kFirst[4] + 2 * e + 1] = flip ? -t5[e] : t5[e];
    raw[kFirst[5] + 2 * e] = t6[e];
    raw[kFirst[5] + 2 * e + 1] = flip ? t6[e] + kPi : t6[e];
  }
  // NormalizeAngle's first step as arithmetic: a − 0 and a + (−0) are a
  // itself, zeros included, so these are its a − 2π, a + 2π or a exactly.
  // Within ±9 (< 3π) that step is all it does.
  constexpr double kDown[2] = {0.0, kTwoPi};
  constexpr double kUp[2] = {-0.0, kTwoPi};
  constexpr int kJointOf[34] = {0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3,
                                3, 3, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4,
                                4, 4, 5, 5, 5, 5, 5, 5, 5, 5};
  double offset[6], sign[6], lo[6], hi[6];
  for (int i = 0; i < 6; ++i) {
    offset[i] = m.offset_rad[i];
    sign[i] = m.sign[i];
    lo[i] = m.q_min_rad[i] - kLimitToleranceRad;
    hi[i] = m.q_max_rad[i] + kLimitToleranceRad;
  }
  double q[34];
  bool in[34];
  bool far = false;
  for (int n = 0; n < 34; ++n) {
    const int i = kJointOf[n];
    const double a = (raw[n] - offset[i]) * sign[i];
    raw[n] = a;
    far |= !(std::abs(a) <= 9.0);
    q[n] = (a - kDown[a > kPi]) + kUp[a <= -kPi];
  }
  if (far) [[unlikely]] {
    for (int n = 0; n < 34; ++n) q[n] = NormalizeAngle(raw[n]);
  }
  for (int n = 0; n < 34; ++n) {
    const int i = kJointOf[n];
    in[n] = (q[n] >= lo[i]) & (q[n] <= hi[i]);
  }
  int valid = 0;
  for (int j = 0; j < 8; ++j) {
    const int e = j >> 1;
    const int sh = e >> 1;
    const int at[6] = {sh,
                       kFirst[1] + e,
                       kFirst[2] + e,
                       kFirst[3] + j,
                       kFirst[4] + j,
                       kFirst[5] + j};
    IkSolution& sol = out->branch[j];
    bool all_in = true;
    for (int i = 0; i < 6; ++i) {
      sol.q[i] = q[at[i]];
      all_in &= in[at[i]];
    }
    sol.config = {sh == 0 ? Shoulder::kFront : Shoulder::kBack,
                  (e & 1) == 0 ? Elbow::kUp : Elbow::kDown,
                  (j & 1) == 0 ? Wrist::kNoFlip : Wrist::kFlip};
    sol.reachable = reach[sh];
    // The angles are in (−π, π], within π of 0, so WrapIntoLimits(0) leaves
    // them as they are when they are all within the limits.
    sol.in_limits = all_in || WrapIntoLimits(m, Joints::Zero(), &sol.q);
    valid += sol.valid() ? 1 : 0;
  }
  return valid;
}

}  // namespace utcell::kinematics::reference
