#pragma once

// The one place that defines the frame letters and the monogram convention.
//
// `X_AB` is the pose of frame B measured and expressed in frame A
// (Eigen::Isometry3d), `R_AB` its rotation, `p_AB` its translation (mm). A
// point known in B maps to A as `p_A = X_AB * p_B`, and poses chain when the
// inner letters match: `X_AC = X_AB * X_BC`; `X_BA = X_AB.inverse()`. Seed 000
// writes the same quantity as a left superscript/subscript: its ₘˢT is `X_SM`
// (the master base M seen from the slave base S).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string_view>

namespace utcell::geometry {

/// Every frame letter used in a monogram name anywhere in the code, with its
/// one spelling (DESIGN.md, "Conventions"). Code about either arm of the cell
/// uses B, F and T for the arm's base, flange and tool; code about a pair of
/// probes that need not be on robots uses Tx and Rx. In the convention's
/// examples above and in functions that take any frame the caller picks
/// (MakeIsometry's R_AB, cell::ArmCapsules' X_AB) A, B and C are placeholders,
/// not the frames below.
/// Names that an API response or a stored file carries ("X_W_point",
/// "X_base_tool", the error fields "X_WT" and "positioner.X_WR") are part of
/// the contract and keep their spelling.
enum class Frame {
  kW,   ///< workpiece (part) frame, in which CAM trajectories are given
  kM,   ///< master robot base
  kS,   ///< slave robot base
  kFM,  ///< master flange
  kFS,  ///< slave flange
  kTM,  ///< master tool (probe) frame
  kTS,  ///< slave tool (probe) frame
  kP,  ///< trajectory point frame {P_i} (the paper's {F_i}), Z = outward normal
  kC,  ///< cell frame, fixed to the floor; bases and positioner stand in it
  kB,  ///< the base of either arm (M or S), in code that serves both
  kF,  ///< the flange of either arm (FM or FS)
  kT,  ///< the tool of either arm (TM or TS)
  kA,  ///< the positioner's rotary axis, Z along it: X_CW(θ) = X_CA·Rz(θ)·X_AW
  kW0,  ///< the part frame W where it stands at positioner angle 0
  kTx,  ///< transmitting probe (through transmission; TM when the master sends)
  kRx,  ///< receiving probe (through transmission)
};

/// Points that are not frames carry a name of their own after the frame they
/// are expressed in: `p_BWc`, the wrist centre (the OPW paper's C) in B.

/// The letter(s) used in monogram names: "W", "M", "S", "FM", "FS", "TM", "TS",
/// "P", "C", "B", "F", "T", "A", "W0", "Tx", "Rx".
constexpr std::string_view FrameLetter(Frame frame) {
  switch (frame) {
    case Frame::kW:
      return "W";
    case Frame::kM:
      return "M";
    case Frame::kS:
      return "S";
    case Frame::kFM:
      return "FM";
    case Frame::kFS:
      return "FS";
    case Frame::kTM:
      return "TM";
    case Frame::kTS:
      return "TS";
    case Frame::kP:
      return "P";
    case Frame::kC:
      return "C";
    case Frame::kB:
      return "B";
    case Frame::kF:
      return "F";
    case Frame::kT:
      return "T";
    case Frame::kA:
      return "A";
    case Frame::kW0:
      return "W0";
    case Frame::kTx:
      return "Tx";
    case Frame::kRx:
      return "Rx";
  }
  return "?";
}

/// A human-readable name of the frame, for messages ("workpiece", "master
/// base", ...).
constexpr std::string_view FrameDescription(Frame frame) {
  switch (frame) {
    case Frame::kW:
      return "workpiece";
    case Frame::kM:
      return "master base";
    case Frame::kS:
      return "slave base";
    case Frame::kFM:
      return "master flange";
    case Frame::kFS:
      return "slave flange";
    case Frame::kTM:
      return "master tool";
    case Frame::kTS:
      return "slave tool";
    case Frame::kP:
      return "trajectory point";
    case Frame::kC:
      return "cell";
    case Frame::kB:
      return "robot base";
    case Frame::kF:
      return "robot flange";
    case Frame::kT:
      return "robot tool";
    case Frame::kA:
      return "positioner axis";
    case Frame::kW0:
      return "workpiece at positioner angle 0";
    case Frame::kTx:
      return "transmitter";
    case Frame::kRx:
      return "receiver";
  }
  return "?";
}

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegPerRad = 180.0 / kPi;
inline constexpr double kRadPerDeg = kPi / 180.0;

/// Default tolerance for accepting a matrix as a rotation: max |RᵀR − I| entry
/// and |det R − 1|. Loose enough for matrices printed with 7–8 significant
/// digits.
inline constexpr double kRotationTolerance = 1e-6;

/// X_AB from R_AB and p_AB (mm). No check: use it for values the engine
/// computed.
Eigen::Isometry3d MakeIsometry(const Eigen::Matrix3d& R_AB,
                               const Eigen::Vector3d& p_AB);

/// True when every entry is finite, RᵀR = I and det R = +1 within `tolerance`.
bool IsRotation(const Eigen::Matrix3d& R,
                double tolerance = kRotationTolerance);

/// The rotation nearest to `A` in the Frobenius norm (polar factor through the
/// SVD), with det = +1: a reflection is turned into the nearest proper rotation
/// by flipping the axis of the smallest singular value. Throws
/// InvalidArgument(field, ...) if `A` has a non-finite entry or rank < 2 (no
/// rotation is meaningfully nearest).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& A,
                                std::string_view field = "rotation");

/// A pose from a homogeneous 4×4 matrix given by a caller, validated: all
/// entries finite, last row 0 0 0 1 (within `tolerance`), the 3×3 block a
/// rotation (see IsRotation). The accepted rotation is snapped to the nearest
/// exact rotation so that later products stay orthonormal. Throws
/// InvalidArgument(field, ...) naming what is wrong.
Eigen::Isometry3d IsometryFromMatrix(const Eigen::Matrix4d& T,
                                     std::string_view field,
                                     double tolerance = kRotationTolerance);

/// The angle (rad, in [0, π]) of the rotation R_aᵀ·R_b that takes one
/// orientation to the other; accurate for tiny and for near-π angles (atan2 of
/// the axis-angle parts).
double AngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

}  // namespace utcell::geometry
