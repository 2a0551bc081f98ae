#include "engine/kinematics/opw.h"

#include <Eigen/SVD>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "engine/core/errors.h"
#include "engine/core/format.h"
#include "engine/kinematics/atan2.h"

#if defined(__x86_64__) && defined(__GLIBC__) && defined(__GNUC__) && \
    !defined(__clang__)
#define UTCELL_IK_TARGET_CLONES __attribute__((target_clones("avx", "default")))
#else
#define UTCELL_IK_TARGET_CLONES
#endif

namespace utcell::kinematics {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
// Below these the direction that defines q1 (wrist centre on the J1 axis) or q4
// (θ5 = 0 or π) is rounding noise, so the hint decides instead.
constexpr double kAxisTolMm = 1e-9;
constexpr double kWristTol = 1e-12;

// c ? x : y without a branch: the IK's angles are random enough that a
// mispredicted branch per joint costs more than the arithmetic.
double Select(bool c, double x, double y) {
  const std::uint64_t mask = -static_cast<std::uint64_t>(c);
  return std::bit_cast<double>((std::bit_cast<std::uint64_t>(x) & mask) |
                               (std::bit_cast<std::uint64_t>(y) & ~mask));
}

// (−π, π]. The IK's angles are within one turn of that range, so one step of
// 2π comes first and std::remainder (slow) only serves the rest.
double NormalizeAngle(double a) {
  a = Select(a > kPi, a - kTwoPi, Select(a <= -kPi, a + kTwoPi, a));
  if (a > kPi || a <= -kPi) [[unlikely]] {
    a = std::remainder(a, kTwoPi);
    if (a <= -kPi) a += kTwoPi;
  }
  return a;
}

Joints ToModel(const OpwModel& m, const Joints& q) {
  return m.sign.cwiseProduct(q) + m.offset_rad;
}

// sign is ±1, so dividing by it is multiplying.
double ToControllerJoint(const OpwModel& m, int i, double theta) {
  return (theta - m.offset_rad[i]) * m.sign[i];
}

double ToModelJoint(const OpwModel& m, int i, double q) {
  return m.sign[i] * q + m.offset_rad[i];
}

// Rz(a)·Ry(b) from the cosines and sines of a and b.
Eigen::Matrix3d RzRy(double ca, double sa, double cb, double sb) {
  Eigen::Matrix3d r;
  r << ca * cb, -sa, ca * sb,  //
      sa * cb, ca, sa * sb,    //
      -sb, 0.0, cb;
  return r;
}

// Rz(a)·Ry(b).
Eigen::Matrix3d RzRy(double a, double b) {
  return RzRy(std::cos(a), std::sin(a), std::cos(b), std::sin(b));
}

// Rz(a)·Ry(b)·Rz(c) from the cosines and sines of a, b and c.
Eigen::Matrix3d Zyz(double ca, double sa, double cb, double sb, double cc,
                    double sc) {
  Eigen::Matrix3d r;
  r << ca * cb * cc - sa * sc, -ca * cb * sc - sa * cc, ca * sb,  //
      sa * cb * cc + ca * sc, -sa * cb * sc + ca * cc, sa * sb,   //
      -sb * cc, sb * sc, cb;
  return r;
}

// Rz(a)·Ry(b)·Rz(c).
Eigen::Matrix3d Zyz(double a, double b, double c) {
  return Zyz(std::cos(a), std::sin(a), std::cos(b), std::sin(b), std::cos(c),
             std::sin(c));
}

// p_BWc from the cosines and sines of θ1, θ2 and θ2 + θ3.
Eigen::Vector3d WristCentreOf(const OpwModel& m, double c1, double s1,
                              double c2, double s2, double c23, double s23) {
  const double x = m.a1_mm + m.c2_mm * s2 + m.c3_mm * s23 + m.a2_mm * c23;
  const double z = m.c1_mm + m.c2_mm * c2 + m.c3_mm * c23 - m.a2_mm * s23;
  return {c1 * x - s1 * m.b_mm, s1 * x + c1 * m.b_mm, z};
}

// θ6 = atan2(y, x) such that Rz(θ6) is the z-rotation nearest
// Ry(θ5)ᵀ·Rz(θ4)ᵀ·M, from the cosines and sines of θ4 and θ5. Exact whenever M
// = Rz(θ4)·Ry(θ5)·Rz(θ6) has a solution for these θ4, θ5, which makes it the
// robust way to get θ6 near θ5 = 0, where M's own entries for θ6 are rounding
// noise.
void Theta6Arguments(const Eigen::Matrix3d& M, double c4, double s4, double c5,
                     double s5, double* y, double* x) {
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

double Theta6(const Eigen::Matrix3d& M, double c4, double s4, double c5,
              double s5) {
  double y, x;
  Theta6Arguments(M, c4, s4, c5, s5, &y, &x);
  return std::atan2(y, x);
}

// θ5, θ6 given θ4 (cos c4, sin s4): θ5 tilts ẑ within the plane that θ4 allows
// toward M's ẑ column, θ6 is Theta6. `along` = c4·M02 + s4·M12.
void WristFromAlong(const Eigen::Matrix3d& M, double c4, double s4,
                    double along, double* t5, double* t6) {
  *t5 = std::atan2(along, M(2, 2));
  const double n = std::sqrt(along * along + M(2, 2) * M(2, 2));
  const double c5 = n > 0 ? M(2, 2) / n : 1.0;
  const double s5 = n > 0 ? along / n : 0.0;
  *t6 = Theta6(M, c4, s4, c5, s5);
}

// The best θ5, θ6 for a given θ4 (exact when M admits that θ4).
void WristGivenQ4(const Eigen::Matrix3d& M, double t4, double* t5, double* t6) {
  const double c4 = std::cos(t4), s4 = std::sin(t4);
  WristFromAlong(M, c4, s4, c4 * M(0, 2) + s4 * M(1, 2), t5, t6);
}

// atan2(b, x), without the call for b = +0 (no lateral offset), where it is
// +0 for x ≥ +0 and π for x ≤ −0.
[[gnu::always_inline]] inline double Atan2OfB(double b, double x) {
  if (b == 0.0 && !std::signbit(b) && !std::isnan(x)) {
    return std::signbit(x) ? kPi : 0.0;
  }
  return Atan2(b, x);
}

// Two lanes of doubles and their comparison masks (GCC's vector extensions:
// each operation is the IEEE one of each lane, so the results are those of the
// scalar code, bit for bit).
using V2 = double __attribute__((vector_size(16)));
using M2 = std::int64_t __attribute__((vector_size(16)));
// Two of those side by side, four lanes: one AVX instruction per operation in
// the AVX clone of the IK, two SSE2 ones otherwise (each lane's operation is
// still the scalar one). Only inside inlined functions, whose ABI (32-byte
// vectors without AVX) does not matter.
using V4 = double __attribute__((vector_size(32)));
using M4 = std::int64_t __attribute__((vector_size(32)));

V2 Broadcast(double x) { return V2{x, x}; }
// {a, b}[i], {a, b}[j] (lanes 0, 1 of a, then 2, 3 of b).
template <int i, int j>
V2 Pick(V2 a, V2 b) {
  return __builtin_shufflevector(a, b, i, j);
}
void Store(V2 v, double* p) { std::memcpy(p, &v, sizeof(v)); }
V2 Abs(V2 x) {
  constexpr std::int64_t kNoSign = 0x7fffffffffffffff;
  return std::bit_cast<V2>(std::bit_cast<M2>(x) & M2{kNoSign, kNoSign});
}
// std::sqrt's value without its errno check (a compare and a branch on the
// argument before the instruction).
double Sqrt(double x) {
#ifdef __SSE2__
  return __builtin_ia32_sqrtsd(V2{x, 0.0})[0];
#else
  return std::sqrt(x);
#endif
}

// Both square roots in one instruction where there is one for it (the same
// IEEE square root as std::sqrt's).
V2 Sqrt(V2 x) {
#ifdef __SSE2__
  return __builtin_ia32_sqrtpd(x);
#else
  return V2{std::sqrt(x[0]), std::sqrt(x[1])};
#endif
}

// The same in four lanes (two square-root instructions).
[[gnu::always_inline]] inline void Sqrt(V4* x) {
  const V2 lo = Sqrt(V2(__builtin_shufflevector(*x, *x, 0, 1)));
  const V2 hi = Sqrt(V2(__builtin_shufflevector(*x, *x, 2, 3)));
  *x = __builtin_shufflevector(lo, hi, 0, 1, 2, 3);
}

// A joint's model → controller map, in both lanes.
struct JointRange {
  V2 offset, sign;
};
JointRange RangeOf(const OpwModel& m, int i) {
  return {Broadcast(m.offset_rad[i]), Broadcast(m.sign[i])};
}

// Model angles a mapped to the controller and brought into (−π, π] by
// NormalizeAngle's first step, as arithmetic: v − 0 and v − (+0) are v itself,
// zeros included, so these are v − 2π, v + 2π or v exactly. Within ±9 (< 3π)
// that step is all NormalizeAngle does; *far gets the lanes set where a value
// is beyond that (or NaN).
V2 ToControllerInRange(V2 a, const JointRange& r, M2* far) {
  const V2 v = (a - r.offset) * r.sign;
  *far |= ~(Abs(v) <= Broadcast(9.0));
  const V2 down = v > Broadcast(kPi) ? Broadcast(kTwoPi) : Broadcast(0.0);
  const V2 up = v <= Broadcast(-kPi) ? Broadcast(-kTwoPi) : Broadcast(0.0);
  return (v - down) - up;
}

// The same with NormalizeAngle, for any value.
V2 ToControllerNormalized(V2 a, const OpwModel& m, int i) {
  return V2{NormalizeAngle((a[0] - m.offset_rad[i]) * m.sign[i]),
            NormalizeAngle((a[1] - m.offset_rad[i]) * m.sign[i])};
}

// NormalizeAngle's first step for angles known to be within ±9 (the fast
// path of ToControllerInRange, without the map to the controller).
V2 NormalizeStep(V2 v) {
  const V2 down = v > Broadcast(kPi) ? Broadcast(kTwoPi) : Broadcast(0.0);
  const V2 up = v <= Broadcast(-kPi) ? Broadcast(-kTwoPi) : Broadcast(0.0);
  return (v - down) - up;
}

// NormalizeStep of a and b.
[[gnu::always_inline]] inline void NormalizeStep(V2* a, V2* b) {
  const V4 v = __builtin_shufflevector(*a, *b, 0, 1, 2, 3);
  constexpr V4 kZero = {0.0, 0.0, 0.0, 0.0};
  const V4 down =
      v > V4{kPi, kPi, kPi, kPi} ? V4{kTwoPi, kTwoPi, kTwoPi, kTwoPi} : kZero;
  const V4 up = v <= V4{-kPi, -kPi, -kPi, -kPi}
                    ? V4{-kTwoPi, -kTwoPi, -kTwoPi, -kTwoPi}
                    : kZero;
  const V4 r = (v - down) - up;
  *a = __builtin_shufflevector(r, r, 0, 1);
  *b = __builtin_shufflevector(r, r, 2, 3);
}

// All bits set in the lanes of a and b within the limits lo, hi (tolerance
// included).
[[gnu::always_inline]] inline void Inside(V2 a, V2 b, double lo, double hi,
                                          M2* in_a, M2* in_b) {
  const V4 v = __builtin_shufflevector(a, b, 0, 1, 2, 3);
  const M4 in = (v >= V4{lo, lo, lo, lo}) & (v <= V4{hi, hi, hi, hi});
  *in_a = __builtin_shufflevector(in, in, 0, 1);
  *in_b = __builtin_shufflevector(in, in, 2, 3);
}

// The model angles of the distinct joint values of the IK's eight branches:
// q1 = {front, back}; q2, q3 per shoulder = {e = 2·sh, 2·sh + 1}; q4–q6 per
// shoulder/elbow branch e = {no flip, flip}.
struct BranchAngles {
  V2 q1, q2[2], q3[2], q4[4], q5[4], q6[4];
};

// Each angle mapped to the controller and brought into (−π, π], for any arm
// and any angle (the IK's uncommon case, out of line).
[[gnu::noinline]] BranchAngles ToControllerAll(const OpwModel& m,
                                               BranchAngles a) {
  JointRange range[6];
  for (int i = 0; i < 6; ++i) range[i] = RangeOf(m, i);
  BranchAngles c;
  M2 far = {0, 0};
  c.q1 = ToControllerInRange(a.q1, range[0], &far);
  for (int sh = 0; sh < 2; ++sh) {
    c.q2[sh] = ToControllerInRange(a.q2[sh], range[1], &far);
    c.q3[sh] = ToControllerInRange(a.q3[sh], range[2], &far);
  }
  for (int e = 0; e < 4; ++e) {
    c.q4[e] = ToControllerInRange(a.q4[e], range[3], &far);
    c.q5[e] = ToControllerInRange(a.q5[e], range[4], &far);
    c.q6[e] = ToControllerInRange(a.q6[e], range[5], &far);
  }
  if ((far[0] | far[1]) != 0) {
    // Some angle is far out (a hint many turns away): all of them again, the
    // slow way.
    c.q1 = ToControllerNormalized(a.q1, m, 0);
    for (int sh = 0; sh < 2; ++sh) {
      c.q2[sh] = ToControllerNormalized(a.q2[sh], m, 1);
      c.q3[sh] = ToControllerNormalized(a.q3[sh], m, 2);
    }
    for (int e = 0; e < 4; ++e) {
      c.q4[e] = ToControllerNormalized(a.q4[e], m, 3);
      c.q5[e] = ToControllerNormalized(a.q5[e], m, 4);
      c.q6[e] = ToControllerNormalized(a.q6[e], m, 5);
    }
  }
  return c;
}

// What the IK's last stage needs to know of an arm.
struct ModelFacts {
  // Every offset is +0 and every sign +1: the model angles are the
  // controller's, (θ − 0)·1 = θ exactly.
  bool identity = true;
  // WrapIntoLimits(q_ref = 0) can neither change a joint vector with every
  // joint in (−π, π] nor find it in limits when it is not: each joint's range
  // holds all of (−π, π] or lies inside it with a margin that no 2π variant
  // of an out-of-limit value can cross.
  bool wrap_moot = true;
  // Bit i: joint i's limits hold all of (−π, π].
  unsigned holds_all = 0;
  // Joint i's limits with the tolerance, q_min − kLimitToleranceRad and q_max
  // + kLimitToleranceRad.
  double lo[6] = {}, hi[6] = {};
};

ModelFacts ComputeFacts(const OpwModel& m) {
  constexpr double kMargin = 1e-6;
  ModelFacts f;
  for (int i = 0; i < 6; ++i) {
    const double lo = m.q_min_rad[i] - kLimitToleranceRad;
    const double hi = m.q_max_rad[i] + kLimitToleranceRad;
    const bool holds_all = (lo <= -kPi) & (hi >= kPi);
    const bool inside = (lo >= -kPi + kMargin) & (hi <= kPi - kMargin);
    f.wrap_moot &= holds_all | inside;
    f.holds_all |= static_cast<unsigned>(holds_all) << i;
    f.lo[i] = lo;
    f.hi[i] = hi;
    f.identity &= (std::bit_cast<std::uint64_t>(m.offset_rad[i]) == 0) &
                  (m.sign[i] == 1.0);
  }
  return f;
}

// ψ3, k and the facts of an arm, computed from the last arm seen and kept per
// thread: its a2, c3, offsets, signs and limits (the key) bit for bit.
struct ArmFacts {
  double k = 0;     // √(a2² + c3²)
  double psi3 = 0;  // atan2(a2, c3)
  ModelFacts facts;
};
struct ArmCache {
  bool set = false;
  double key[26] = {};  // offsets, signs, q_min, q_max, a2, c3
  ArmFacts arm;
};
thread_local ArmCache arm_cache;

[[gnu::noinline]] void ComputeArm(const OpwModel& m) {
  ArmCache& c = arm_cache;
  const Joints* joints[4] = {&m.offset_rad, &m.sign, &m.q_min_rad,
                             &m.q_max_rad};
  for (int i = 0; i < 4; ++i) {
    std::memcpy(c.key + 6 * i, joints[i]->data(), 6 * sizeof(double));
  }
  c.key[24] = m.a2_mm;
  c.key[25] = m.c3_mm;
  c.arm.k = std::hypot(m.a2_mm, m.c3_mm);
  c.arm.psi3 = std::atan2(m.a2_mm, m.c3_mm);
  c.arm.facts = ComputeFacts(m);
  c.set = true;
}

M2 Load2(const double* p) {
  M2 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

[[gnu::always_inline]] inline const ArmFacts& ArmOf(const OpwModel& m) {
  ArmCache& c = arm_cache;
  const Joints* joints[4] = {&m.offset_rad, &m.sign, &m.q_min_rad,
                             &m.q_max_rad};
  // The key compared four doubles at a time (as 64-bit integers: bit for
  // bit).
  M4 differ4 = {0, 0, 0, 0};
  M2 differ2 = Load2(c.key + 24) ^ M2 {
    std::bit_cast<std::int64_t>(m.a2_mm), std::bit_cast<std::int64_t>(m.c3_mm)
  };
#pragma GCC unroll 4
  for (int i = 0; i < 4; ++i) {
    M4 was, is;
    std::memcpy(&was, c.key + 6 * i, sizeof(was));
    std::memcpy(&is, joints[i]->data(), sizeof(is));
    differ4 |= was ^ is;
    differ2 |= Load2(c.key + 6 * i + 4) ^ Load2(joints[i]->data() + 4);
  }
  const std::int64_t differ = (differ4[0] | differ4[1]) |
                              (differ4[2] | differ4[3]) |
                              (differ2[0] | differ2[1]);
  if (differ != 0 || !c.set) [[unlikely]] {
    ComputeArm(m);
  }
  return c.arm;
}

// Eigen's allFinite, four entries at a time: x − x is +0 for a finite x and
// NaN for an infinity or NaN, and a sum of such values is +0 exactly when each
// is.
bool AllFinite(const Eigen::Matrix4d& x) {
  V4 v0, v1, v2, v3;
  std::memcpy(&v0, x.data(), sizeof(v0));
  std::memcpy(&v1, x.data() + 4, sizeof(v1));
  std::memcpy(&v2, x.data() + 8, sizeof(v2));
  std::memcpy(&v3, x.data() + 12, sizeof(v3));
  const V4 sum = ((v0 - v0) + (v1 - v1)) + ((v2 - v2) + (v3 - v3));
  return ((sum[0] + sum[1]) + (sum[2] + sum[3])) == 0.0;
}

}  // namespace

void ValidateModel(const OpwModel& m) {
  if (m.name.empty()) throw InvalidArgument("name", "OpwModel.name is empty");
  const double lengths[] = {m.a1_mm, m.a2_mm, m.b_mm, m.c1_mm,
                            m.c2_mm, m.c3_mm, m.c4_mm};
  const char* names[] = {"a1_mm", "a2_mm", "b_mm", "c1_mm",
                         "c2_mm", "c3_mm", "c4_mm"};
  for (int i = 0; i < 7; ++i) {
    if (!std::isfinite(lengths[i])) {
      throw InvalidArgument(
          names[i], "OpwModel " + m.name + ": " + names[i] + " is not finite");
    }
  }
  if (!(m.c2_mm > 0)) {
    throw InvalidArgument("c2_mm", "OpwModel " + m.name +
                                       ": c2_mm = " + FormatNumber(m.c2_mm) +
                                       " must be > 0 (upper-arm length)");
  }
  if (!(std::hypot(m.a2_mm, m.c3_mm) > 0)) {
    throw InvalidArgument(
        "c3_mm",
        "OpwModel " + m.name + ": a2_mm and c3_mm are both 0 (no forearm)");
  }
  for (int i = 0; i < 6; ++i) {
    std::string j =
        "[";  // built stepwise: g++ 12 -Wrestrict misfires on "[" + s
    j += std::to_string(i);
    j += ']';
    if (m.sign[i] != 1.0 && m.sign[i] != -1.0) {
      throw InvalidArgument("sign" + j, "OpwModel " + m.name + ": sign" + j +
                                            " = " + FormatNumber(m.sign[i]) +
                                            " must be +1 or -1");
    }
    if (!std::isfinite(m.offset_rad[i])) {
      throw InvalidArgument(
          "offset_rad" + j,
          "OpwModel " + m.name + ": offset_rad" + j + " is not finite");
    }
    if (!std::isfinite(m.q_min_rad[i]) || !std::isfinite(m.q_max_rad[i]) ||
        !(m.q_min_rad[i] < m.q_max_rad[i])) {
      throw InvalidArgument("q_min_rad" + j,
                            "OpwModel " + m.name + ": joint " +
                                std::to_string(i + 1) + " limits [" +
                                FormatNumber(m.q_min_rad[i]) + ", " +
                                FormatNumber(m.q_max_rad[i]) +
                                "] rad must be finite with min < max");
    }
    if (!std::isfinite(m.max_speed_rad_per_s[i]) ||
        !(m.max_speed_rad_per_s[i] > 0)) {
      throw InvalidArgument("max_speed_rad_per_s" + j,
                            "OpwModel " + m.name + ": joint " +
                                std::to_string(i + 1) + " max speed " +
                                FormatNumber(m.max_speed_rad_per_s[i]) +
                                " rad/s must be finite and > 0");
    }
  }
}

Eigen::Vector3d WristCentre(const OpwModel& m, const Joints& q) {
  const Joints t = ToModel(m, q);
  const double t23 = t[1] + t[2];
  return WristCentreOf(m, std::cos(t[0]), std::sin(t[0]), std::cos(t[1]),
                       std::sin(t[1]), std::cos(t23), std::sin(t23));
}

Eigen::Isometry3d ForwardKinematics(const OpwModel& m, const Joints& q) {
  const Joints t = ToModel(m, q);
  const Eigen::Matrix3d R = RzRy(t[0], t[1] + t[2]) * Zyz(t[3], t[4], t[5]);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = WristCentre(m, q) + m.c4_mm * R.col(2);
  return X;
}

double DistanceFromMultipleOfPi(double a) {
  // remainder(−a, π) = −remainder(a, π): the distance is x's. The multiple
  // n·π nearest x (ties to the even n) is taken off exactly: x − π for x in
  // [π/2, 2π] and x − 2π for x in [π, 4π] are differences of doubles within
  // a factor of two of each other (Sterbenz), exact as the remainder is.
  const double x = std::abs(a);
  if (x <= 0.5 * kPi) return x;  // n = 0 (π/2 itself: a tie, n = 0)
  if (x <= 2 * kPi) {
    const double d1 = x - kPi;  // ≥ −π/2 here
    // n = 1 below 3π/2, else n = 2 (3π/2 itself: a tie, n = 2; either way
    // the distance is π/2).
    return d1 < 0.5 * kPi ? std::abs(d1) : 2 * kPi - x;
  }
  return std::abs(std::remainder(a, kPi));  // far out, infinite or NaN
}

FlangeAndWrist ForwardKinematicsAndWrist(const OpwModel& m, const Joints& q) {
  // ForwardKinematics's and WristCentre's arithmetic on the same values:
  // only the repeated sines and cosines are gone.
  const Joints t = ToModel(m, q);
  const double t23 = t[1] + t[2];
  FlangeAndWrist out;
  out.c1 = std::cos(t[0]);
  out.s1 = std::sin(t[0]);
  out.c2 = std::cos(t[1]);
  out.s2 = std::sin(t[1]);
  const double c23 = std::cos(t23), s23 = std::sin(t23);
  const Eigen::Matrix3d R = RzRy(out.c1, out.s1, c23, s23) *
                            Zyz(std::cos(t[3]), std::sin(t[3]), std::cos(t[4]),
                                std::sin(t[4]), std::cos(t[5]), std::sin(t[5]));
  out.p_BWc = WristCentreOf(m, out.c1, out.s1, out.c2, out.s2, c23, s23);
  out.X_BF = Eigen::Isometry3d::Identity();
  out.X_BF.linear() = R;
  out.X_BF.translation() = out.p_BWc + m.c4_mm * R.col(2);
  return out;
}

Configuration ConfigurationOf(const OpwModel& m, const Joints& q) {
  const Joints t = ToModel(m, q);
  const double t23 = t[1] + t[2];
  const double x = m.a1_mm + m.c2_mm * std::sin(t[1]) +
                   m.c3_mm * std::sin(t23) + m.a2_mm * std::cos(t23);
  const double beta = NormalizeAngle(t[2] + Atan2(m.a2_mm, m.c3_mm));
  Configuration c;
  c.shoulder = x >= 0 ? Shoulder::kFront : Shoulder::kBack;
  const bool up = c.shoulder == Shoulder::kFront ? beta >= 0 : beta <= 0;
  c.elbow = up ? Elbow::kUp : Elbow::kDown;
  c.wrist = NormalizeAngle(t[4]) >= 0 ? Wrist::kNoFlip : Wrist::kFlip;
  return c;
}

std::string ToString(const Configuration& c) {
  std::string s = c.shoulder == Shoulder::kFront ? "front" : "back";
  s += c.elbow == Elbow::kUp ? "/up" : "/down";
  s += c.wrist == Wrist::kNoFlip ? "/noflip" : "/flip";
  return s;
}

bool WithinLimits(const OpwModel& m, const Joints& q) {
  for (int i = 0; i < 6; ++i) {
    if (!(q[i] >= m.q_min_rad[i] - kLimitToleranceRad &&
          q[i] <= m.q_max_rad[i] + kLimitToleranceRad)) {
      return false;
    }
  }
  return true;
}

bool WrapIntoLimits(const OpwModel& m, const Joints& q_ref, Joints* q) {
  for (int i = 0; i < 6; ++i) {
    const double v = (*q)[i];
    const double lo = m.q_min_rad[i] - kLimitToleranceRad;
    const double hi = m.q_max_rad[i] + kLimitToleranceRad;
    // Common case: in limits and within π of q_ref, so no other variant is
    // nearer.
    if (v >= lo && v <= hi && std::abs(q_ref[i] - v) <= kPi) continue;
    if (!std::isfinite(v)) return false;
    const double k_min = std::ceil((lo - v) / kTwoPi);
    const double k_max = std::floor((hi - v) / kTwoPi);
    if (k_min > k_max) return false;
    // The distance to q_ref is 2π·|k − t|, so the nearest allowed k is round(t)
    // clamped into the allowed range.
    const double k =
        std::clamp(std::round((q_ref[i] - v) / kTwoPi), k_min, k_max);
    (*q)[i] = v + kTwoPi * k;
  }
  return true;
}

double MinMoveTimeS(const OpwModel& m, const Joints& q_from,
                    const Joints& q_to) {
  return ((q_to - q_from).cwiseAbs().cwiseQuotient(m.max_speed_rad_per_s))
      .maxCoeff();
}

int IkSolutions::num_valid() const {
  int n = 0;
  for (const IkSolution& s : branch) n += s.valid() ? 1 : 0;
  return n;
}

// Compiled twice where the toolchain can pick at load time (an ifunc): for AVX
// (three-operand vector code, a few % faster here; AVX has no FMA, so the
// results are the same bits) and for the baseline x86-64.
UTCELL_IK_TARGET_CLONES
int InverseKinematics(const OpwModel& m, const Eigen::Isometry3d& X_BF,
                      IkSolutions* out, const Joints& hint) {
  if (!AllFinite(X_BF.matrix())) [[unlikely]] {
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

  const ArmFacts& arm = ArmOf(m);
  const double k = arm.k;
  const double psi3 = arm.psi3;
  const double rho = Sqrt(p_BWc.x() * p_BWc.x() + p_BWc.y() * p_BWc.y());
  const double b = m.b_mm;
  // The wrist centre must lie outside the cylinder of radius |b| about J1.
  const bool shoulder_ok = rho >= std::abs(b) - kReachToleranceMm;
  // For b = ±0 that is √(ρ·ρ), which is ρ exactly (a correctly rounded square
  // root of a correctly rounded square) unless ρ·ρ underflows.
  const double s = b == 0.0 && rho >= 1e-150
                       ? rho
                       : Sqrt(std::max(0.0, (rho - b) * (rho + b)));
  const bool on_axis = rho < kAxisTolMm && std::abs(b) < kAxisTolMm;
  const double pz = p_BWc.z() - m.c1_mm;
  const double c2 = m.c2_mm;

  // Per shoulder, the two lanes: 0 front (x' = s), 1 back (x' = −s).
  const V2 px = (on_axis ? Broadcast(0.0) : V2{s, -s}) - Broadcast(m.a1_mm);
  const V2 d2 = px * px + Broadcast(pz * pz);
  const V2 d = Sqrt(d2);
  const M2 reach_v = (d <= Broadcast(c2 + k + kReachToleranceMm)) &
                     (d >= Broadcast(std::abs(c2 - k) - kReachToleranceMm));
  const bool reach[2] = {shoulder_ok && reach_v[0] != 0,
                         shoulder_ok && reach_v[1] != 0};
  V2 cos_beta =
      ((d2 - Broadcast(c2 * c2)) - Broadcast(k * k)) / Broadcast(2.0 * c2 * k);
  // std::clamp(cos_beta, −1, 1), NaN kept.
  cos_beta = cos_beta < Broadcast(-1.0)
                 ? Broadcast(-1.0)
                 : (Broadcast(1.0) < cos_beta ? Broadcast(1.0) : cos_beta);
  const V2 sin_beta =
      Sqrt((Broadcast(1.0) - cos_beta) * (Broadcast(1.0) + cos_beta));
  const V2 lean_y = Broadcast(k) * sin_beta;
  const V2 lean_x = Broadcast(c2) + Broadcast(k) * cos_beta;
  const double phi = Atan2(p_BWc.y(), p_BWc.x());
  double atan_b[2] = {0.0, 0.0}, phi2[2], beta[2], lean[2];
  for (int sh = 0; sh < 2; ++sh) phi2[sh] = Atan2(px[sh], pz);
  if (!on_axis) {
    atan_b[0] = Atan2OfB(b, s);
    atan_b[1] = Atan2OfB(b, -s);
  }
  for (int sh = 0; sh < 2; ++sh) beta[sh] = Acos(cos_beta[sh]);
  // atan2 is odd in its first argument, so the elbow's two signs share it.
  for (int sh = 0; sh < 2; ++sh) lean[sh] = Atan2(lean_y[sh], lean_x[sh]);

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
  // Four lanes: the branches e = 2·shoulder + elbow.
  double t4[4], t5[4], t6[4];
  bool wrist_singular[4];
  bool any_singular;
  {
    V4 m_[3][3];  // M(i, j) of branch e: m_[i][j][e]
    V4 c23v, s23v;
    std::memcpy(&c23v, c23, sizeof(c23v));
    std::memcpy(&s23v, s23, sizeof(s23v));
    const V4 c1v = {c1[0], c1[0], c1[1], c1[1]};
    const V4 s1v = {s1[0], s1[0], s1[1], s1[1]};
    const V4 zero = {0.0, 0.0, 0.0, 0.0};
    const V4 rc[3][3] = {{c1v * c23v, -s1v, c1v * s23v},
                         {s1v * c23v, c1v, s1v * s23v},
                         {-s23v, zero, c23v}};
#pragma GCC unroll 8
    for (int i = 0; i < 3; ++i) {
#pragma GCC unroll 8
      for (int j = 0; j < 3; ++j) {
        const V4 r0 = {R(0, j), R(0, j), R(0, j), R(0, j)};
        const V4 r1 = {R(1, j), R(1, j), R(1, j), R(1, j)};
        const V4 r2 = {R(2, j), R(2, j), R(2, j), R(2, j)};
        m_[i][j] = (rc[0][i] * r0 + rc[1][i] * r1) + rc[2][i] * r2;
      }
    }
    const V4 m02 = m_[0][2], m12 = m_[1][2], m22 = m_[2][2];
    V4 along = m02 * m02 + m12 * m12;
    Sqrt(&along);
    const M4 singular = along <= V4{kWristTol, kWristTol, kWristTol, kWristTol};
    V4 c4 = m02 / along;
    V4 s4 = m12 / along;
#pragma GCC unroll 4
    for (int e = 0; e < 4; ++e) wrist_singular[e] = singular[e] != 0;
    any_singular =
        ((singular[0] | singular[1]) | (singular[2] | singular[3])) != 0;
    if (any_singular) [[unlikely]] {
      for (int e = 0; e < 4; ++e) {
        if (!wrist_singular[e]) continue;
        const double q4 = ToModelJoint(m, 3, hint[3]);
        c4[e] = std::cos(q4);
        s4[e] = std::sin(q4);
        along[e] = c4[e] * m02[e] + s4[e] * m12[e];
      }
    }
    V4 n = along * along + m22 * m22;
    Sqrt(&n);
    const M4 positive = n > zero;
    const V4 c5 = positive ? m22 / n : V4{1.0, 1.0, 1.0, 1.0};
    const V4 s5 = positive ? along / n : zero;
    // Theta6Arguments: A = Rz(θ4)ᵀ·M (rows 0, 1), N = Ry(θ5)ᵀ·A.
    const V4 a00 = c4 * m_[0][0] + s4 * m_[1][0];
    const V4 a01 = c4 * m_[0][1] + s4 * m_[1][1];
    const V4 a10 = -s4 * m_[0][0] + c4 * m_[1][0];
    const V4 a11 = -s4 * m_[0][1] + c4 * m_[1][1];
    const V4 n00 = c5 * a00 - s5 * m_[2][0];
    const V4 n01 = c5 * a01 - s5 * m_[2][1];
    const V4 y6 = a10 - n01;
    const V4 x6 = n00 + a11;
    // Called for a singular branch too (without a branch per call); its θ4 is
    // replaced by the hint's below.
#pragma GCC unroll 4
    for (int e = 0; e < 4; ++e) t4[e] = Atan2(m12[e], m02[e]);
    if (any_singular) [[unlikely]] {
      for (int e = 0; e < 4; ++e) {
        if (wrist_singular[e]) t4[e] = ToModelJoint(m, 3, hint[3]);
      }
    }
#pragma GCC unroll 4
    for (int e = 0; e < 4; ++e) t5[e] = Atan2(along[e], m22[e]);
#pragma GCC unroll 4
    for (int e = 0; e < 4; ++e) t6[e] = Atan2(y6[e], x6[e]);
  }

  // The distinct joint values of the eight branches, joint by joint, each
  // mapped to the controller, brought into (−π, π] and checked against the
  // limits once: q1 = {front, back}; q2, q3 per shoulder = {e = 2·sh, 2·sh +
  // 1}; q4–q6 per shoulder/elbow e = {no flip, flip}.
  BranchAngles angles;
  V2& q1 = angles.q1;
  V2(&q2)[2] = angles.q2;
  V2(&q3)[2] = angles.q3;
  V2(&q4)[4] = angles.q4;
  V2(&q5)[4] = angles.q5;
  V2(&q6)[4] = angles.q6;
  q1 = V2{t1[0], t1[1]};
#pragma GCC unroll 2
  for (int sh = 0; sh < 2; ++sh) {
    q2[sh] = V2{t2[2 * sh], t2[2 * sh + 1]};
    q3[sh] = V2{t3[2 * sh], t3[2 * sh + 1]};
  }
#pragma GCC unroll 4
  for (int e = 0; e < 4; ++e) {
    q4[e] = V2{t4[e], t4[e] + kPi};
    q5[e] = V2{t5[e], -t5[e]};
    q6[e] = V2{t6[e], t6[e] + kPi};
  }
  if (any_singular) [[unlikely]] {
    // At the singularity both wrist branches coincide; keep q4 = hint in both.
#pragma GCC unroll 4
    for (int e = 0; e < 4; ++e) {
      if (!wrist_singular[e]) continue;
      q4[e] = Broadcast(t4[e]);
      q5[e] = Broadcast(t5[e]);
      q6[e] = Broadcast(t6[e]);
    }
  }
  const ModelFacts& facts = arm.facts;
  // The common case: no hint among the angles, the model angles are the
  // controller's (no offsets, signs +1) and all are finite. Then they are
  // within 2π of 0, NormalizeAngle's first step is all it does, and a joint
  // whose limits hold all of (−π, π] needs no check.
  bool fast = facts.identity && !on_axis && !any_singular;
  if (fast) {
    // A sum of the 34 values is finite exactly when each is (they are all
    // within a few π when finite); four lanes at a time.
    V4 sum = __builtin_shufflevector(q2[0], q2[1], 0, 1, 2, 3) +
             __builtin_shufflevector(q3[0], q3[1], 0, 1, 2, 3);
#pragma GCC unroll 2
    for (int e = 0; e < 4; e += 2) {
      sum += (__builtin_shufflevector(q4[e], q4[e + 1], 0, 1, 2, 3) +
              __builtin_shufflevector(q5[e], q5[e + 1], 0, 1, 2, 3)) +
             __builtin_shufflevector(q6[e], q6[e + 1], 0, 1, 2, 3);
    }
    const V2 sum2 = (__builtin_shufflevector(sum, sum, 0, 1) +
                     __builtin_shufflevector(sum, sum, 2, 3)) +
                    q1;
    const M2 finite = Abs(sum2) <= Broadcast(1e300);
    fast = (finite[0] & finite[1]) != 0;
  }
  unsigned check = 0x3f;  // bit i: joint i's limits are checked
  if (fast) [[likely]] {
    q1 = NormalizeStep(q1);
    NormalizeStep(&q2[0], &q2[1]);
    NormalizeStep(&q3[0], &q3[1]);
#pragma GCC unroll 2
    for (int e = 0; e < 4; e += 2) {
      NormalizeStep(&q4[e], &q4[e + 1]);
      NormalizeStep(&q5[e], &q5[e + 1]);
      NormalizeStep(&q6[e], &q6[e + 1]);
    }
    check = ~facts.holds_all & 0x3f;
  } else {
    angles = ToControllerAll(m, angles);
  }
  // Per joint, all bits set in the lanes within its limits.
  constexpr M2 kAll = {-1, -1};
  M2 in1 = kAll, in2[2] = {kAll, kAll}, in3[2] = {kAll, kAll};
  M2 in4[4] = {kAll, kAll, kAll, kAll}, in5[4] = {kAll, kAll, kAll, kAll};
  M2 in6[4] = {kAll, kAll, kAll, kAll};
  if (check & 1) {
    in1 = (q1 >= Broadcast(facts.lo[0])) & (q1 <= Broadcast(facts.hi[0]));
  }
  if (check & 2) {
    Inside(q2[0], q2[1], facts.lo[1], facts.hi[1], &in2[0], &in2[1]);
  }
  if (check & 4) {
    Inside(q3[0], q3[1], facts.lo[2], facts.hi[2], &in3[0], &in3[1]);
  }
#pragma GCC unroll 2
  for (int e = 0; e < 4; e += 2) {
    if (check & 8) {
      Inside(q4[e], q4[e + 1], facts.lo[3], facts.hi[3], &in4[e], &in4[e + 1]);
    }
    if (check & 16) {
      Inside(q5[e], q5[e + 1], facts.lo[4], facts.hi[4], &in5[e], &in5[e + 1]);
    }
    if (check & 32) {
      Inside(q6[e], q6[e + 1], facts.lo[5], facts.hi[5], &in6[e], &in6[e + 1]);
    }
  }
  // Per branch pair e = {no flip, flip}: all bits set where every joint is in
  // limits; and where, besides, the branch is reachable.
  M2 in456[4], valid_m[4];
#pragma GCC unroll 2
  for (int sh = 0; sh < 2; ++sh) {
    const std::int64_t reach_sh = -static_cast<std::int64_t>(reach[sh]);
    const M2 in123 = M2{in1[sh], in1[sh]} & in2[sh] & in3[sh];  // {elbows}
    const M2 in123e[2] = {__builtin_shufflevector(in123, in123, 0, 0),
                          __builtin_shufflevector(in123, in123, 1, 1)};
#pragma GCC unroll 2
    for (int l = 0; l < 2; ++l) {
      const int e = 2 * sh + l;
      in456[e] = in4[e] & in5[e] & in6[e] & in123e[l];
      valid_m[e] = in456[e] & M2{reach_sh, reach_sh};
    }
  }
  // IkSolution's flags (config, reachable, in_limits: five bytes, then
  // padding) of a branch pair as two 8-byte words, each written at once.
  static_assert(sizeof(Configuration) == 3 && sizeof(bool) == 1);
  static_assert(
      offsetof(IkSolution, reachable) == offsetof(IkSolution, config) + 3 &&
      offsetof(IkSolution, in_limits) == offsetof(IkSolution, config) + 4 &&
      offsetof(IkSolution, config) + 8 <= sizeof(IkSolution));
  constexpr std::int64_t kReachableByte = std::int64_t{1} << 24;
  constexpr std::int64_t kInLimitsByte = std::int64_t{1} << 32;
  // Written two joints at a time (the joint vectors are 16-byte aligned).
#pragma GCC unroll 4
  for (int e = 0; e < 4; ++e) {
    const int sh = e >> 1, l = e & 1;
    const V2 q12 =
        sh == 0 ? (l == 0 ? Pick<0, 2>(q1, q2[0]) : Pick<0, 3>(q1, q2[0]))
                : (l == 0 ? Pick<1, 2>(q1, q2[1]) : Pick<1, 3>(q1, q2[1]));
    const V2 q3e =
        l == 0 ? Pick<0, 0>(q3[sh], q3[sh]) : Pick<1, 1>(q3[sh], q3[sh]);
    const V2 q34[2] = {Pick<0, 2>(q3e, q4[e]), Pick<0, 3>(q3e, q4[e])};
    const V2 q56[2] = {Pick<0, 2>(q5[e], q6[e]), Pick<1, 3>(q5[e], q6[e])};
    // Bytes shoulder, elbow, wrist (the enums' values), reachable, in_limits.
    const std::int64_t config = sh | (l << 8);
    const M2 flags =
        M2{config, config | (1 << 16)} |
        (reach[sh] ? M2{kReachableByte, kReachableByte} : M2{0, 0}) |
        (in456[e] & M2{kInLimitsByte, kInLimitsByte});
#pragma GCC unroll 2
    for (int w = 0; w < 2; ++w) {
      IkSolution& sol = out->branch[2 * e + w];
      Store(q12, sol.q.data());
      Store(q34[w], sol.q.data() + 2);
      Store(q56[w], sol.q.data() + 4);
      const std::int64_t word = flags[w];
      std::memcpy(
          reinterpret_cast<unsigned char*>(&sol) + offsetof(IkSolution, config),
          &word, sizeof(word));
    }
  }
  const M2 valid_sum = (valid_m[0] + valid_m[1]) + (valid_m[2] + valid_m[3]);
  int valid = -static_cast<int>(valid_sum[0] + valid_sum[1]);
  if (!facts.wrap_moot) [[unlikely]] {
    // The angles are in (−π, π], within π of 0, so WrapIntoLimits(0) leaves
    // an in-limit joint as it is, and finds the 2π variant of the others.
    valid = 0;
    for (IkSolution& sol : out->branch) {
      sol.in_limits =
          sol.in_limits || WrapIntoLimits(m, Joints::Zero(), &sol.q);
      valid += sol.valid() ? 1 : 0;
    }
  }
  return valid;
}

bool SelectNearest(const OpwModel& m, const IkSolutions& solutions,
                   const Joints& q_prev, const SelectOptions& options,
                   Selection* out) {
  if (!q_prev.allFinite()) {
    throw InvalidArgument("q_prev",
                          "SelectNearest(" + m.name +
                              "): the previous joint vector is not finite");
  }
  if (!options.weight.allFinite() || (options.weight.array() < 0).any()) {
    throw InvalidArgument(
        "weight",
        "SelectNearest(" + m.name + "): joint weights must be finite and >= 0");
  }
  if (!(options.wrist_hold_rad >= 0)) {
    throw InvalidArgument("wrist_hold_rad",
                          "SelectNearest(" + m.name + "): wrist_hold_rad = " +
                              FormatNumber(options.wrist_hold_rad) +
                              " must be >= 0");
  }
  out->branch = -1;
  out->wrist_held = false;
  out->distance = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 8; ++i) {
    const IkSolution& sol = solutions.branch[i];
    if (!sol.valid()) continue;
    Joints q = sol.q;
    const double t5 = ToModelJoint(m, 4, q[4]);
    const bool in_band = DistanceFromMultipleOfPi(t5) < options.wrist_hold_rad;
    if (options.config) {
      const Configuration& want = *options.config;
      if (sol.config.shoulder != want.shoulder ||
          sol.config.elbow != want.elbow) {
        continue;
      }
      if (sol.config.wrist != want.wrist && !in_band) continue;
    }
    if (in_band) {
      const Eigen::Matrix3d M =
          Zyz(ToModelJoint(m, 3, q[3]), t5, ToModelJoint(m, 5, q[5]));
      double t5_held, t6_held;
      WristGivenQ4(M, ToModelJoint(m, 3, q_prev[3]), &t5_held, &t6_held);
      q[3] = q_prev[3];
      q[4] = NormalizeAngle(ToControllerJoint(m, 4, t5_held));
      q[5] = ToControllerJoint(m, 5, t6_held);
    }
    if (!WrapIntoLimits(m, q_prev, &q)) continue;
    const double dist = options.weight.dot((q - q_prev).cwiseAbs2());
    if (dist < out->distance) {
      out->branch = i;
      out->q = q;
      out->config = sol.config;
      out->wrist_held = in_band;
      out->distance = dist;
    }
  }
  if (out->branch < 0) out->distance = 0;
  return out->branch >= 0;
}

bool InverseKinematicsNearest(const OpwModel& m, const Eigen::Isometry3d& X_BF,
                              const Joints& q_prev,
                              const SelectOptions& options,
                              IkSolutions* workspace, Selection* out) {
  InverseKinematics(m, X_BF, workspace, q_prev);
  return SelectNearest(m, *workspace, q_prev, options, out);
}

void GeometricJacobian(const OpwModel& m, const Joints& q, Jacobian* J) {
  const Joints t = ToModel(m, q);
  const double c1 = std::cos(t[0]), s1 = std::sin(t[0]);
  const Eigen::Matrix3d R_c = RzRy(t[0], t[1] + t[2]);
  const Eigen::Matrix3d R = R_c * Zyz(t[3], t[4], t[5]);
  const Eigen::Vector3d p_BWc = WristCentre(m, q);
  const Eigen::Vector3d p_BF = p_BWc + m.c4_mm * R.col(2);

  const Eigen::Vector3d y_arm(-s1, c1, 0.0);
  const Eigen::Vector3d x_arm(c1, s1, 0.0);
  const Eigen::Vector3d o2 = m.a1_mm * x_arm + Eigen::Vector3d(0, 0, m.c1_mm);
  const Eigen::Vector3d o3 =
      o2 + m.c2_mm *
               (std::sin(t[1]) * x_arm + Eigen::Vector3d(0, 0, std::cos(t[1])));
  const Eigen::Vector3d axis[6] = {
      Eigen::Vector3d::UnitZ(),
      y_arm,
      y_arm,
      R_c.col(2),
      R_c * Eigen::Vector3d(-std::sin(t[3]), std::cos(t[3]), 0.0),
      R.col(2)};
  const Eigen::Vector3d origin[6] = {
      Eigen::Vector3d::Zero(), o2, o3, p_BWc, p_BWc, p_BWc};
  for (int i = 0; i < 6; ++i) {
    J->block<3, 1>(0, i) = m.sign[i] * axis[i].cross(p_BF - origin[i]);
    J->block<3, 1>(3, i) = m.sign[i] * axis[i];
  }
}

SingularityMeasures MeasureSingularity(const OpwModel& m, const Joints& q) {
  const Joints t = ToModel(m, q);
  const double t23 = t[1] + t[2];
  const double x = m.a1_mm + m.c2_mm * std::sin(t[1]) +
                   m.c3_mm * std::sin(t23) + m.a2_mm * std::cos(t23);
  const double beta = t[2] + std::atan2(m.a2_mm, m.c3_mm);
  SingularityMeasures s;
  s.wrist_rad = DistanceFromMultipleOfPi(t[4]);
  s.elbow_rad = DistanceFromMultipleOfPi(beta);
  s.shoulder_radius_mm = std::hypot(x, m.b_mm);
  s.shoulder_plane_mm = std::abs(x);
  s.manipulability = m.c2_mm * std::hypot(m.a2_mm, m.c3_mm) *
                     std::abs(std::sin(beta)) * std::abs(x) *
                     std::abs(std::sin(t[4]));
  return s;
}

double InverseConditionNumber(const Jacobian& J, double length_scale_mm) {
  if (!(length_scale_mm > 0) || !std::isfinite(length_scale_mm)) {
    throw InvalidArgument("length_scale_mm",
                          "InverseConditionNumber: length_scale_mm = " +
                              FormatNumber(length_scale_mm) +
                              " must be finite and > 0");
  }
  Jacobian scaled = J;
  scaled.topRows<3>() /= length_scale_mm;
  const Eigen::JacobiSVD<Jacobian> svd(scaled);
  // JacobiSVD sorts the singular values in decreasing order.
  const double s_max = svd.singularValues()[0];
  const double s_min = svd.singularValues()[5];
  return s_max > 0 ? s_min / s_max : 0.0;
}

}  // namespace utcell::kinematics
