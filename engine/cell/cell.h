#pragma once

// The fixed description of the dual-robot cell of seed 000 (§2.1, §4): the
// master Stäubli RX160 carrying the extension arm that reaches inside the
// semi-enclosed part, the slave TX90XL outside, their probes facing each other
// on the surface normal, and a one-axis positioner that turns the part.
//
// Frames (engine/geometry/frames.h letters, plus):
//   C  the cell frame: floor at z = 0, z up. Everything fixed is placed in C.
//   R  the positioner's rotary-axis frame (its z = the rotation axis), fixed
//      in C; the part frame W is mounted on it: X_CW(θ) = X_CA·Rz(θ)·X_AW.
//   M, S  the robot bases (on the base plates, robots.md), X_CM, X_CS.
//   FM, FS  flanges; TM, TS tools: origin at the centre of the probe face,
//      +Z = the probe axis pointing out of the face into the beam.
//
// Why a positioner: with fixed robots the slave cannot go round a tube
// (OD 250 mm) nor reach all four outer walls of a box, and the master's
// extension arm would have to orbit inside. A positioner turning the part so
// that the scanned patch faces the slave is what such cells use. The box and
// the plate sit on a turntable (vertical axis, angle constant for one scan,
// chosen so that the wall faces the slave); the tube lies on a horizontal
// rotary axis along its own axis and is turned per scan line (the angle is
// carried per point in the plan, so one job covers 360°).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/cell/collision.h"
#include "engine/cell/mesh_obstacle.h"
#include "engine/kinematics/opw.h"
#include "engine/parts/mesh.h"

namespace utcell::cell {

class MeshWall;  // engine/cell/mesh_wall.h

enum class MasterTool {
  kExtensionArm,  ///< the long bar of seed 000 with the probe looking sideways
  kProbe,         ///< the probe straight on the flange (seed 000 Fig. 2a/b)
};
/// "extension_arm" | "probe"; parses the same (throws InvalidArgument
/// ("master_tool", ...) for another string).
std::string_view ToString(MasterTool tool);
MasterTool ParseMasterTool(std::string_view text);

/// The cell's two arms: the master (transmitter, inside the part) and the
/// slave (receiver, outside).
enum class Robot { kMaster, kSlave };

enum class PartKind { kPlate, kSemiEnclosedBox, kTube, kMesh };
std::string_view ToString(PartKind kind);

/// The part's dimensions (mm), in the conventions of API.md (W frame):
/// plate: length (x) × width (y) × thickness, W at a corner of the top face,
///   material z ∈ [−t, 0];
/// box: length (x) × width (y) × height (z), wall thickness, open top, W at
///   the outer bottom corner;
/// tube: outer diameter, wall thickness, length along W z; closed at z = 0
///   when open_ends = 1;
/// mesh: the scanned sheet and its (u, v) chart (`mesh`), the wall
///   thickness_mm behind it (the surface's own).
struct PartDimensions {
  PartKind kind = PartKind::kSemiEnclosedBox;
  double length_mm = 0;
  double width_mm = 0;
  double height_mm = 0;
  double thickness_mm = 0;
  double outer_diameter_mm = 0;
  int open_ends = 1;
  std::shared_ptr<const parts::MeshSurface> mesh;  ///< kMesh only
};

/// Seed 000's parts: PMMA box 520 × 500 × 400, 12 mm walls; tube OD 250,
/// wall 25, 1500 long, one end closed; a plate 300 × 200 × 10.
PartDimensions PaperBoxDimensions();
PartDimensions PaperTubeDimensions();
PartDimensions PlateDimensions(double length_mm = 300, double width_mm = 200,
                               double thickness_mm = 10);

/// Throws InvalidArgument("part.<member>", ...) unless the lengths of the
/// kind are finite and positive and the walls fit.
void ValidateDimensions(const PartDimensions& dims);

/// Collision geometry of the part, in W.
struct PartGeometry {
  PartKind kind = PartKind::kSemiEnclosedBox;
  std::vector<Aabb> boxes_W;  ///< box walls and bottom; plate and its clamp
  bool has_tube = false;
  TubeShell tube_W;  ///< valid when has_tube
  Aabb bounds_W;     ///< bounding box of everything above (broad phase)
  /// kMesh: the wall (in W), its box bounds_W.
  std::shared_ptr<const MeshWall> mesh_wall;
};

/// The part's solids from its dimensions (plate: the plate plus a clamp
/// below the middle of its y = 0 edge, leaving both faces free).
PartGeometry MakePartGeometry(const PartDimensions& dims);

/// A tool: its pose on the flange and its collision capsules (flange frame).
struct ToolModel {
  std::string name;
  Eigen::Isometry3d X_FT = Eigen::Isometry3d::Identity();
  std::vector<Capsule> capsules_F;
  /// The extension arm's bar direction in T (from the probe towards the
  /// flange), used for the "parallel to the tube axis" figure; zero for a
  /// plain probe.
  Eigen::Vector3d bar_direction_T = Eigen::Vector3d::Zero();
};

/// The extension arm: a bar of `length_mm` straight out of the flange (along
/// flange z), radius `bar_radius_mm`; at its end a holder carries the probe
/// sideways: the probe face sits `probe_offset_mm` off the bar axis along
/// flange x, the probe axis (TM z) along flange x, TM x = −flange z (pointing
/// back along the bar to the flange), so X_FMTM = Trans(offset, 0, length)·
/// Ry(90°).
struct ExtensionArmDimensions {
  double length_mm = 650;
  double bar_radius_mm = 20;
  double probe_offset_mm = 80;
  double probe_radius_mm = 15;
  double probe_length_mm = 40;
};
ToolModel MakeExtensionArm(const ExtensionArmDimensions& dims = {});

/// A probe in a short holder straight on the flange: X_FT = Trans(0, 0,
/// length_mm) (TZ = flange z); capsules: the holder (radius 25) and the probe
/// (radius probe_radius_mm, the last probe_length_mm, ending at the face).
ToolModel MakeFlangeProbe(std::string name, double length_mm = 250,
                          double probe_radius_mm = 15,
                          double probe_length_mm = 40);

/// Radii (mm) of the capsules put round an arm's links (see ArmCapsules).
struct ArmGeometry {
  double base_radius_mm = 0;
  double upper_arm_radius_mm = 0;
  double forearm_radius_mm = 0;
  double wrist_radius_mm = 0;
};
/// Rough envelopes of the RX160 (base 230, upper arm 140, forearm 110, wrist
/// 80) and the TX90XL (170, 100, 80, 65).
ArmGeometry Rx160Geometry();
ArmGeometry Tx90XlGeometry();

/// The link capsules of an arm in the frame of X_AB (A, e.g. C or W):
/// [0] base column (base plate → J2 height), [1] shoulder (J1 axis → J2),
/// [2] upper arm (J2 → elbow), [3] forearm (elbow → wrist centre),
/// [4] wrist (wrist centre → flange). Never throws, never allocates.
inline constexpr int kArmCapsules = 5;
void ArmCapsules(const kinematics::OpwModel& model, const ArmGeometry& geom,
                 const Eigen::Isometry3d& X_AB, const kinematics::Joints& q,
                 std::array<Capsule, kArmCapsules>* out);
/// The same, with the flange pose the caller already has: X_BF =
/// ForwardKinematics(model, q) (the result is then the same bit for bit).
void ArmCapsules(const kinematics::OpwModel& model, const ArmGeometry& geom,
                 const Eigen::Isometry3d& X_AB, const kinematics::Joints& q,
                 const Eigen::Isometry3d& X_BF,
                 std::array<Capsule, kArmCapsules>* out);
/// The same from the pose's ForwardKinematicsAndWrist(model, q), bit for bit:
/// no sine or cosine of its own.
void ArmCapsules(const kinematics::OpwModel& model, const ArmGeometry& geom,
                 const Eigen::Isometry3d& X_AB,
                 const kinematics::FlangeAndWrist& pose,
                 std::array<Capsule, kArmCapsules>* out);

/// The one-axis positioner: X_CW(θ) = X_CA·Rz(θ)·X_AW.
struct Positioner {
  std::string name;
  Eigen::Isometry3d X_CA = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_AW = Eigen::Isometry3d::Identity();
  double min_rad = -2 * 3.14159265358979323846;
  double max_rad = 2 * 3.14159265358979323846;
  double max_speed_rad_per_s = 1.5707963267948966;  // 90 °/s
  /// true: the angle follows each point (tube); false: one angle per scan.
  bool track_each_point = false;
};

/// The fixed description of the cell for one part.
struct CellModel {
  std::string preset;
  kinematics::OpwModel master;
  kinematics::OpwModel slave;
  ArmGeometry master_geometry;
  ArmGeometry slave_geometry;
  Eigen::Isometry3d X_CM = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_CS = Eigen::Isometry3d::Identity();
  MasterTool master_tool_kind = MasterTool::kExtensionArm;
  ToolModel master_tool;
  ToolModel slave_tool;
  PartDimensions part;
  PartGeometry part_geometry;
  Positioner positioner;
  /// Where the master's tool should leave the part, in W (box: +z, out of
  /// the open top; tube: +z, to the open end; plate: +y, up): the tool roll
  /// about the probe axis is chosen so that the bar points this way.
  Eigen::Vector3d exit_direction_W = Eigen::Vector3d::UnitZ();
  /// The direction (in C) the scanned patch's outward normal is turned to by
  /// the positioner: towards the slave.
  Eigen::Vector3d patch_normal_C = -Eigen::Vector3d::UnitX();
  /// The cell checks' collision threshold (mm): CheckOptions's default for
  /// the preset, a stored cell's clearance_mm (engine/cell/cell_description.h).
  double clearance_mm = 25;
  /// The controllers' interpolation cycle (ms): the Stäubli's 4 in the
  /// preset, a stored cell's cycle_ms; the scan's emulated controllers run
  /// at it.
  double cycle_ms = 4;
  /// Solids fixed in C besides the part (a stored cell's obstacles; none in
  /// the preset), checked by engine/cell/obstacles.h.
  std::vector<Aabb> obstacle_boxes_C;
  std::vector<Capsule> obstacle_capsules_C;
  /// Uploaded STLs placed in C (a stored cell's mesh obstacles).
  std::vector<std::shared_ptr<const MeshObstacle>> obstacle_meshes_C;
  /// Boxes first, then capsules, then meshes.
  std::vector<std::string> obstacle_names;
};

/// X_CW at positioner angle θ (rad). Never throws.
Eigen::Isometry3d PartPlacement(const CellModel& cell, double positioner_rad);

/// Where the robots stand (mm, rad, in C; the bases on the floor z = 0).
struct CellLayout {
  double master_x_mm = 0, master_y_mm = 0, master_yaw_rad = 0;
  double slave_x_mm = 0, slave_y_mm = 0, slave_yaw_rad = 0;
};
/// The layout of the dual_staubli preset (see the .cc for how it was chosen).
CellLayout DualStaubliLayout();

/// A mesh part's chart frame K in W: its origin the surface point at the
/// centre of the chart's bounds (the chart plane's point there when that is
/// a hole) moved t/2 into the wall, its axes x = e_u, y = e_v, z = e_n
/// (parts::MeshChart). A fixture holds a mesh by K as it holds a plate by
/// its centre (W x = length, y = width, z = the normal). part.kind is kMesh
/// with its mesh; never throws.
Eigen::Isometry3d MeshChartFrame(const PartDimensions& part);

/// The "dual_staubli" preset: RX160 master, TX90XL slave, the tools, the
/// positioner set up for this kind of part, and the robots at `layout`.
/// Throws InvalidArgument as ValidateDimensions.
CellModel DualStaubliPreset(const PartDimensions& part,
                            MasterTool master_tool = MasterTool::kExtensionArm,
                            const CellLayout& layout = DualStaubliLayout());

}  // namespace utcell::cell
