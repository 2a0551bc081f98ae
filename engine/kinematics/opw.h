#pragma once

// Kinematics of 6R arms with an ortho-parallel base and a spherical wrist
// ("OPW", Brandstötter, Angerer, Hofbaur, Austrian Robotics Workshop 2014):
// forward kinematics, the closed-form inverse with all eight branches, branch
// selection along a path, the geometric Jacobian and distance-to-singularity
// measures.
//
// Model/data split: `OpwModel` is the fixed description of one arm; every
// function takes it by const reference and writes into caller-provided outputs,
// so the per-pose calls never allocate.
//
// Frames (monogram notation, engine/geometry/frames.h), generic for one arm:
//   B  the robot base, origin on the base plate on the J1 axis, z up along J1,
//   x the
//      direction the arm reaches at q = 0 (J2 sits at height c1 above the
//      origin); for the cell: B = M (master) or S (slave).
//   F  the flange (FM / FS); at q = 0 its axes are parallel to B's and it sits
//   at
//      (a1 + a2, b, c1 + c2 + c3 + c4).
//   C  the wrist centre (the common point of the J4, J5, J6 axes).
//
// Joint values: `Joints` are the controller's joint values in rad. The model
// angles used in the geometry are θᵢ = signᵢ·qᵢ + offsetᵢ (all +1 and 0 for the
// Stäubli arms).
//
// Geometry (derived from the OPW parameters): with θ23 = θ2 + θ3,
// k = √(a2² + c3²), ψ3 = atan2(a2, c3),
//   R_BF = Rz(θ1)·Ry(θ23)·Rz(θ4)·Ry(θ5)·Rz(θ6)
//   x' = a1 + c2·sin θ2 + k·sin(θ23 + ψ3),  z' = c1 + c2·cos θ2 + k·cos(θ23 +
//   ψ3) p_BWc = Rz(θ1)·(x', b, z'),  p_BF = p_BWc + c4·R_BF·ẑ.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace utcell::kinematics {

/// Joint vector J1..J6 (rad), controller values.
using Joints = Eigen::Matrix<double, 6, 1>;
/// Geometric Jacobian: rows 0–2 flange-origin linear velocity (mm/rad), rows
/// 3–5 angular velocity (rad/rad), both expressed in B; column i belongs to
/// joint i.
using Jacobian = Eigen::Matrix<double, 6, 6>;

/// Fixed description of one OPW arm (all lengths in mm, see the file comment).
struct OpwModel {
  std::string name;
  double a1_mm = 0;  ///< J1 axis → J2 axis, along x at q = 0
  double a2_mm =
      0;  ///< J3 axis → forearm (J4) axis offset, perpendicular to c3
  double b_mm = 0;   ///< lateral offset of the arm plane (along y at q = 0)
  double c1_mm = 0;  ///< base plate → J2 axis height
  double c2_mm = 0;  ///< J2 axis → J3 axis (upper arm)
  double c3_mm = 0;  ///< J3 axis → wrist centre along the forearm
  double c4_mm = 0;  ///< wrist centre → flange
  Joints offset_rad = Joints::Zero();  ///< θᵢ = signᵢ·qᵢ + offsetᵢ
  Joints sign = Joints::Ones();        ///< each +1 or −1
  Joints q_min_rad = Joints::Constant(-3.14159265358979323846);
  Joints q_max_rad = Joints::Constant(3.14159265358979323846);
  Joints max_speed_rad_per_s = Joints::Ones();
};

/// Tolerance of the joint-limit checks (rad): a joint this far outside its
/// range still counts as in limits, so that poses computed from joints exactly
/// at a limit round-trip through IK (2 µm at 2 m reach).
inline constexpr double kLimitToleranceRad = 1e-9;
/// A wrist-centre position farther than this (mm) outside the reachable shell
/// makes a branch unreachable; closer, the clamped solution misses the pose by
/// at most this.
inline constexpr double kReachToleranceMm = 1e-9;

/// Checks that the model is usable: finite values, c2 > 0, √(a2² + c3²) > 0,
/// signs ±1, q_min < q_max, speeds > 0, a non-empty name.
/// Throws utcell::InvalidArgument naming the offending field.
void ValidateModel(const OpwModel& model);

/// Forward kinematics: X_BF, the flange pose in the base frame (mm). q in rad.
/// No checks (joint limits are not applied); never throws.
Eigen::Isometry3d ForwardKinematics(const OpwModel& model, const Joints& q);

/// p_BWc, the wrist-centre position in the base frame (mm). Never throws.
Eigen::Vector3d WristCentre(const OpwModel& model, const Joints& q);

/// ForwardKinematics(model, q) and WristCentre(model, q) of one pose, bit
/// for bit theirs, with each model angle's sine and cosine computed once: six
/// pairs (θ1, θ2, θ2 + θ3, θ4, θ5, θ6) where the two functions take eight
/// and three. For callers that need both at every pose (the cell's capsules);
/// c1, s1, c2, s2 are the cosines and sines of θ1 and θ2. Never throws.
struct FlangeAndWrist {
  Eigen::Isometry3d X_BF;
  Eigen::Vector3d p_BWc;
  double c1 = 1, s1 = 0, c2 = 1, s2 = 0;
};
FlangeAndWrist ForwardKinematicsAndWrist(const OpwModel& model,
                                         const Joints& q);

/// |std::remainder(a, π)|, the distance (rad) of `a` from the nearest
/// multiple of π, bit for bit, without the library call for |a| ≤ 2π (the
/// singularity measures' angles).
double DistanceFromMultipleOfPi(double a);

// --- configurations
// ---------------------------------------------------------------

/// Front: the wrist centre lies in front of the J1 axis in the arm's own plane
/// (x' ≥ 0 in the file comment); Back: behind it (the arm reaches over its
/// head).
enum class Shoulder : std::uint8_t { kFront = 0, kBack = 1 };
/// Up: the elbow lies above the line J2 → wrist centre (for Front: θ3 + ψ3 ≥ 0,
/// i.e. q3 ≥ 0 for the Stäubli arms; mirrored for Back).
enum class Elbow : std::uint8_t { kUp = 0, kDown = 1 };
/// NoFlip: θ5 ≥ 0 (Stäubli "wpositive"); Flip: θ5 < 0.
enum class Wrist : std::uint8_t { kNoFlip = 0, kFlip = 1 };

struct Configuration {
  Shoulder shoulder = Shoulder::kFront;
  Elbow elbow = Elbow::kUp;
  Wrist wrist = Wrist::kNoFlip;
  friend bool operator==(const Configuration&, const Configuration&) = default;
};

/// Index of a configuration in IkSolutions::branch: 4·shoulder + 2·elbow +
/// wrist.
constexpr int BranchIndex(const Configuration& c) {
  return 4 * static_cast<int>(c.shoulder) + 2 * static_cast<int>(c.elbow) +
         static_cast<int>(c.wrist);
}

/// The configuration flags of a joint vector (at a singularity the flag on the
/// singular side is reported: Front, Up, NoFlip). Never throws.
Configuration ConfigurationOf(const OpwModel& model, const Joints& q);

/// "front/up/noflip" etc., for messages.
std::string ToString(const Configuration& c);

// --- joint limits and speeds
// ------------------------------------------------------

/// True when every joint is within [q_min − tol, q_max + tol], tol =
/// kLimitToleranceRad.
bool WithinLimits(const OpwModel& model, const Joints& q);

/// Moves each joint by a multiple of 2π to the in-limit value nearest q_ref
/// (joints whose range spans less than 2π have at most one such value; J4/J6 at
/// ±270° have one or two; J1 at ±180° two at ±π). Returns false, leaving q
/// partly changed, when some joint has no in-limit value. Never throws.
bool WrapIntoLimits(const OpwModel& model, const Joints& q_ref, Joints* q);

/// Shortest time (s) to move from q_from to q_to with every joint at most at
/// its maximum speed (no acceleration limits). Never throws.
double MinMoveTimeS(const OpwModel& model, const Joints& q_from,
                    const Joints& q_to);

// --- inverse kinematics
// -----------------------------------------------------------

struct IkSolution {
  Joints q =
      Joints::Zero();  ///< controller joints; J-values wrapped into limits
                       ///< by 2π where possible (the in-limit value nearest 0)
  Configuration config;
  bool reachable =
      false;  ///< a geometric solution exists (else q is the clamped,
              ///< nearest attempt and does not reproduce the pose)
  bool in_limits =
      false;  ///< every joint (some 2π variant of it) within limits
  bool valid() const { return reachable && in_limits; }
};

/// The eight branches; branch[BranchIndex(c)] has configuration c.
struct IkSolutions {
  std::array<IkSolution, 8> branch;
  int num_valid() const;
};

/// Closed-form inverse kinematics of the flange pose X_BF (mm; R_BF must be a
/// rotation). Fills all eight branches of *out and returns the number of valid
/// ones (0 for an unreachable pose: reported in the flags, never NaN). Where
/// the solution is not unique the hint decides (controller joints, rad): wrist
/// centre on the J1 axis → q1 = hint[0] (Back: + π); θ5 exactly 0 or π → q4 =
/// hint[3]. Coincident branches (stretched elbow, θ5 = 0) are all reported.
/// Throws utcell::InvalidArgument if X_BF has a non-finite entry.
int InverseKinematics(const OpwModel& model, const Eigen::Isometry3d& X_BF,
                      IkSolutions* out, const Joints& hint = Joints::Zero());

struct SelectOptions {
  /// Distance = Σ wᵢ·(qᵢ − q_prevᵢ)²; weights ≥ 0.
  Joints weight = Joints::Ones();
  /// Only branches with this configuration (nullopt: any). The wrist flag is
  /// not enforced for a candidate inside the wrist-hold band, where both wrist
  /// branches coincide; leaving the singularity on the other side needs config
  /// = nullopt or the new flag.
  std::optional<Configuration> config;
  /// |θ5| (or |θ5 ∓ π|) below this (rad): q4 is held at q_prev[3], θ5 and θ6
  /// are fitted to the pose with that q4. The pose then deviates by at most
  /// this angle about an axis normal to the flange z, i.e. ≤ wrist_hold_rad·(c4
  /// + tool length) mm at the tool tip. 0 disables the hold.
  double wrist_hold_rad = 1e-4;
};

struct Selection {
  int branch = -1;  ///< index into IkSolutions::branch, −1 when none qualifies
  Joints q =
      Joints::Zero();  ///< selected joints, 2π-wrapped nearest q_prev in limits
  Configuration config;
  bool wrist_held = false;  ///< the wrist-hold band was applied
  double distance = 0;      ///< the weighted squared distance to q_prev (rad²)
};

/// Chooses among the valid branches of `solutions` the one nearest q_prev
/// (after wrapping each joint by 2π to its in-limit value nearest q_prev),
/// holding options.config, and applies the wrist-hold band. Returns false
/// (out->branch = −1) when no valid branch qualifies. Throws
/// utcell::InvalidArgument for a negative or non-finite weight or a negative
/// wrist_hold_rad.
bool SelectNearest(const OpwModel& model, const IkSolutions& solutions,
                   const Joints& q_prev, const SelectOptions& options,
                   Selection* out);

/// InverseKinematics (hint = q_prev) followed by SelectNearest; *workspace
/// receives all branches. Returns false when no valid branch qualifies. Throws
/// as those do.
bool InverseKinematicsNearest(const OpwModel& model,
                              const Eigen::Isometry3d& X_BF,
                              const Joints& q_prev,
                              const SelectOptions& options,
                              IkSolutions* workspace, Selection* out);

// --- Jacobian and singularities
// ---------------------------------------------------

/// Geometric Jacobian at the flange origin, expressed in B (see `Jacobian`),
/// with respect to the controller joints. Never throws.
void GeometricJacobian(const OpwModel& model, const Joints& q, Jacobian* J);

struct SingularityMeasures {
  /// Wrist: distance of θ5 from the nearest multiple of π (0 = q4, q6 coupled).
  double wrist_rad = 0;
  /// Elbow: distance of θ3 + ψ3 from the nearest multiple of π (0 = stretched;
  /// = |q3| for the Stäubli arms while |q3| ≤ 90°).
  double elbow_rad = 0;
  /// Shoulder: distance of the wrist centre from the J1 axis (mm).
  double shoulder_radius_mm = 0;
  /// Shoulder, exact: |x'|, the wrist centre's distance from the plane through
  /// J1 normal to the arm plane (= shoulder_radius_mm when b = 0; 0 =
  /// singular).
  double shoulder_plane_mm = 0;
  /// Yoshikawa manipulability √det(J·Jᵀ) = |det J| of the Jacobian in mm and
  /// rad (mm³); closed form c2·k·|sin(θ3 + ψ3)|·|x'|·|sin θ5|.
  double manipulability = 0;
};

/// Distance-to-singularity measures at q (closed form, no Jacobian needed).
/// Never throws.
SingularityMeasures MeasureSingularity(const OpwModel& model, const Joints& q);

/// σ_min/σ_max (0 = singular, 1 = isotropic) of the Jacobian with its linear
/// rows divided by length_scale_mm (the result depends on that scale; the arm's
/// reach c2 + c3 is a natural choice). Uses an SVD (a few µs). Throws
/// utcell::InvalidArgument unless length_scale_mm > 0.
double InverseConditionNumber(const Jacobian& J, double length_scale_mm);

}  // namespace utcell::kinematics
