#include "engine/cell/cell.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>

#include "engine/cell/mesh_wall.h"
#include "engine/core/errors.h"
#include "engine/core/require.h"
#include "engine/kinematics/staubli.h"

namespace utcell::cell {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Where every scanned patch is presented (see DualStaubliPreset).
constexpr double kPatchX = -260;
constexpr double kPatchHeight = 500;

Aabb MakeBox(double x0, double y0, double z0, double x1, double y1, double z1) {
  Aabb box;
  box.lo = Eigen::Vector3d(x0, y0, z0);
  box.hi = Eigen::Vector3d(x1, y1, z1);
  return box;
}

}  // namespace

std::string_view ToString(MasterTool tool) {
  return tool == MasterTool::kProbe ? "probe" : "extension_arm";
}

MasterTool ParseMasterTool(std::string_view text) {
  if (text == "extension_arm") return MasterTool::kExtensionArm;
  if (text == "probe") return MasterTool::kProbe;
  throw InvalidArgument("master_tool", "master_tool \"" + std::string(text) +
                                           "\" is unknown; use "
                                           "\"extension_arm\" or \"probe\"");
}

std::string_view ToString(PartKind kind) {
  switch (kind) {
    case PartKind::kPlate:
      return "plate";
    case PartKind::kSemiEnclosedBox:
      return "semi_enclosed_box";
    case PartKind::kTube:
      return "tube";
    case PartKind::kMesh:
      return "mesh";
  }
  return "?";
}

PartDimensions PaperBoxDimensions() {
  PartDimensions d;
  d.kind = PartKind::kSemiEnclosedBox;
  d.length_mm = 520;
  d.width_mm = 500;
  d.height_mm = 400;
  d.thickness_mm = 12;
  return d;
}

PartDimensions PaperTubeDimensions() {
  PartDimensions d;
  d.kind = PartKind::kTube;
  d.outer_diameter_mm = 250;
  d.thickness_mm = 25;
  d.length_mm = 1500;
  d.open_ends = 1;
  return d;
}

PartDimensions PlateDimensions(double length_mm, double width_mm,
                               double thickness_mm) {
  PartDimensions d;
  d.kind = PartKind::kPlate;
  d.length_mm = length_mm;
  d.width_mm = width_mm;
  d.thickness_mm = thickness_mm;
  return d;
}

namespace {

// A dimension of the part: finite and > 0 mm, named "part.NAME".
void RequireDimension(double value, std::string_view name) {
  RequirePositive(value, "part." + std::string(name),
                  " mm; it must be finite and > 0", name);
}

}  // namespace

void ValidateDimensions(const PartDimensions& d) {
  RequireDimension(d.thickness_mm, "thickness_mm");
  switch (d.kind) {
    case PartKind::kPlate:
      RequireDimension(d.length_mm, "length_mm");
      RequireDimension(d.width_mm, "width_mm");
      return;
    case PartKind::kSemiEnclosedBox:
      RequireDimension(d.length_mm, "length_mm");
      RequireDimension(d.width_mm, "width_mm");
      RequireDimension(d.height_mm, "height_mm");
      if (2 * d.thickness_mm >= std::min(d.length_mm, d.width_mm) ||
          d.thickness_mm >= d.height_mm) {
        throw InvalidArgument("part.thickness_mm",
                              "walls of " + FormatNumber(d.thickness_mm) +
                                  " mm leave no cavity in the box");
      }
      return;
    case PartKind::kTube:
      RequireDimension(d.outer_diameter_mm, "outer_diameter_mm");
      RequireDimension(d.length_mm, "length_mm");
      if (2 * d.thickness_mm >= d.outer_diameter_mm) {
        throw InvalidArgument("part.thickness_mm",
                              "a wall of " + FormatNumber(d.thickness_mm) +
                                  " mm leaves no bore in a tube of OD " +
                                  FormatNumber(d.outer_diameter_mm) + " mm");
      }
      if (d.open_ends != 1 && d.open_ends != 2) {
        throw InvalidArgument(
            "part.open_ends",
            "open_ends = " + std::to_string(d.open_ends) + "; use 1 or 2");
      }
      return;
    case PartKind::kMesh:
      if (!d.mesh)
        throw InvalidArgument("part.mesh", "a mesh part needs its mesh");
      if (d.thickness_mm != d.mesh->wall_thickness_mm()) {
        throw InvalidArgument("part.thickness_mm",
                              "the wall thickness differs from the mesh "
                              "surface's");
      }
      return;
  }
}

PartGeometry MakePartGeometry(const PartDimensions& d) {
  ValidateDimensions(d);
  PartGeometry g;
  g.kind = d.kind;
  const double t = d.thickness_mm;
  switch (d.kind) {
    case PartKind::kPlate: {
      g.boxes_W.push_back(MakeBox(0, 0, -t, d.length_mm, d.width_mm, 0));
      // The clamp grips the middle of the y = 0 edge from below.
      const double xc = 0.5 * d.length_mm;
      g.boxes_W.push_back(MakeBox(xc - 40, -150, -t - 15, xc + 40, 0, 15));
      g.bounds_W = MakeBox(0, -150, -t - 15, d.length_mm, d.width_mm, 15);
      break;
    }
    case PartKind::kSemiEnclosedBox: {
      const double L = d.length_mm, W = d.width_mm, H = d.height_mm;
      g.boxes_W.push_back(MakeBox(0, 0, 0, L, W, t));      // bottom
      g.boxes_W.push_back(MakeBox(0, 0, 0, t, W, H));      // x-
      g.boxes_W.push_back(MakeBox(L - t, 0, 0, L, W, H));  // x+
      g.boxes_W.push_back(MakeBox(0, 0, 0, L, t, H));      // y-
      g.boxes_W.push_back(MakeBox(0, W - t, 0, L, W, H));  // y+
      g.bounds_W = MakeBox(0, 0, 0, L, W, H);
      break;
    }
    case PartKind::kTube: {
      const double ro = 0.5 * d.outer_diameter_mm;
      g.has_tube = true;
      g.tube_W.outer_radius_mm = ro;
      g.tube_W.inner_radius_mm = ro - t;
      g.tube_W.length_mm = d.length_mm;
      g.tube_W.closed_at_z0 = d.open_ends == 1;
      g.tube_W.cap_thickness_mm = t;
      g.bounds_W = MakeBox(-ro, -ro, 0, ro, ro, d.length_mm);
      break;
    }
    case PartKind::kMesh: {
      // The sheet and its wall only: the preset's mesh fixture holds the
      // part from behind its bottom edge, below the scanned chart, and is
      // not modelled (see DualStaubliPreset).
      g.mesh_wall = std::make_shared<const MeshWall>(*d.mesh);
      g.bounds_W = g.mesh_wall->bounds();
      break;
    }
  }
  return g;
}

ToolModel MakeExtensionArm(const ExtensionArmDimensions& d) {
  ToolModel tool;
  tool.name = "extension_arm";
  tool.X_FT = Eigen::Translation3d(d.probe_offset_mm, 0, d.length_mm) *
              Eigen::AngleAxisd(0.5 * kPi, Eigen::Vector3d::UnitY());
  const double probe_back = d.probe_offset_mm - d.probe_length_mm;
  tool.capsules_F.push_back({Eigen::Vector3d(0, 0, 0),
                             Eigen::Vector3d(0, 0, d.length_mm),
                             d.bar_radius_mm});
  tool.capsules_F.push_back({Eigen::Vector3d(0, 0, d.length_mm),
                             Eigen::Vector3d(probe_back, 0, d.length_mm),
                             d.probe_radius_mm});
  tool.capsules_F.push_back(
      {Eigen::Vector3d(probe_back, 0, d.length_mm),
       Eigen::Vector3d(d.probe_offset_mm - d.probe_radius_mm, 0, d.length_mm),
       d.probe_radius_mm});
  tool.bar_direction_T = Eigen::Vector3d::UnitX();
  return tool;
}

ToolModel MakeFlangeProbe(std::string name, double length_mm,
                          double probe_radius_mm, double probe_length_mm) {
  ToolModel tool;
  tool.name = std::move(name);
  tool.X_FT =
      Eigen::Translation3d(0, 0, length_mm) * Eigen::Isometry3d::Identity();
  const double back = length_mm - probe_length_mm;
  tool.capsules_F.push_back(
      {Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, back), 25.0});
  tool.capsules_F.push_back({Eigen::Vector3d(0, 0, back),
                             Eigen::Vector3d(0, 0, length_mm - probe_radius_mm),
                             probe_radius_mm});
  return tool;
}

ArmGeometry Rx160Geometry() { return {230, 140, 110, 80}; }
ArmGeometry Tx90XlGeometry() { return {170, 100, 80, 65}; }

void ArmCapsules(const kinematics::OpwModel& m, const ArmGeometry& g,
                 const Eigen::Isometry3d& X_AB, const kinematics::Joints& q,
                 std::array<Capsule, kArmCapsules>* out) {
  ArmCapsules(m, g, X_AB, q, kinematics::ForwardKinematics(m, q), out);
}

namespace {

// The link capsules from the cosine and sine of θ1 and the sine and cosine
// of θ2 (model angles), the wrist centre and the flange position.
void ArmCapsulesOf(const kinematics::OpwModel& m, const ArmGeometry& g,
                   const Eigen::Isometry3d& X_AB, double c1, double s1,
                   double s2, double c2, const Eigen::Vector3d& wrist,
                   const Eigen::Vector3d& flange,
                   std::array<Capsule, kArmCapsules>* out) {
  auto in_arm_plane = [&](double x, double y, double z) {
    return Eigen::Vector3d(c1 * x - s1 * y, s1 * x + c1 * y, z);
  };
  const Eigen::Vector3d base(0, 0, 0);
  const Eigen::Vector3d shoulder(0, 0, m.c1_mm);
  const Eigen::Vector3d j2 = in_arm_plane(m.a1_mm, 0, m.c1_mm);
  const Eigen::Vector3d elbow =
      in_arm_plane(m.a1_mm + m.c2_mm * s2, m.b_mm, m.c1_mm + m.c2_mm * c2);
  auto& c = *out;
  c[0] = {X_AB * base, X_AB * shoulder, g.base_radius_mm};
  c[1] = {X_AB * shoulder, X_AB * j2, g.upper_arm_radius_mm};
  c[2] = {X_AB * j2, X_AB * elbow, g.upper_arm_radius_mm};
  c[3] = {X_AB * elbow, X_AB * wrist, g.forearm_radius_mm};
  c[4] = {X_AB * wrist, X_AB * flange, g.wrist_radius_mm};
}

}  // namespace

void ArmCapsules(const kinematics::OpwModel& m, const ArmGeometry& g,
                 const Eigen::Isometry3d& X_AB, const kinematics::Joints& q,
                 const Eigen::Isometry3d& X_BF,
                 std::array<Capsule, kArmCapsules>* out) {
  const double t1 = m.sign[0] * q[0] + m.offset_rad[0];
  const double t2 = m.sign[1] * q[1] + m.offset_rad[1];
  ArmCapsulesOf(m, g, X_AB, std::cos(t1), std::sin(t1), std::sin(t2),
                std::cos(t2), kinematics::WristCentre(m, q), X_BF.translation(),
                out);
}

void ArmCapsules(const kinematics::OpwModel& m, const ArmGeometry& g,
                 const Eigen::Isometry3d& X_AB,
                 const kinematics::FlangeAndWrist& pose,
                 std::array<Capsule, kArmCapsules>* out) {
  ArmCapsulesOf(m, g, X_AB, pose.c1, pose.s1, pose.s2, pose.c2, pose.p_BWc,
                pose.X_BF.translation(), out);
}

Eigen::Isometry3d PartPlacement(const CellModel& cell, double positioner_rad) {
  return cell.positioner.X_CA *
         Eigen::AngleAxisd(positioner_rad, Eigen::Vector3d::UnitZ()) *
         cell.positioner.X_AW;
}

// Layout. All parts are presented the same way: the scanned patch is turned
// to face −x_C (the slave) at about x_C = −260 mm, y_C = 0, z_C = 500 mm,
// i.e. in front of the slave at its shoulder height, so one robot layout
// serves every part. The slave (TX90XL) stands on −x facing +x; the master
// (RX160) on +x, behind the part, facing −x, reaching over the box's top (or
// the plate's upper edge) with the flange pointing down and the bar hanging
// into the part, and into the tube from its open end (+y_C).
// The base positions come from a grid search (master x 500–1300 mm, y −400 to
// 1200 mm in 200 mm steps, slave x −1400 to −1000 mm in 200 mm steps) over
// the scans that the preset must serve (the middle 200 × 100 mm of walls x-
// and y- of the paper box, the tube's 250 mm section all round, both faces
// of a 300 × 200 plate), each planned and checked with the extension arm and
// a 25 mm collision threshold; the score was the smallest normalised margin
// (|q5|/20°, |q3|/20°, joint-limit margin/10°, shoulder radius/200 mm,
// clearance/50 mm) over all of them. Several layouts tie at 0.72 (the bar's
// 36 mm clearance in the tube bore, a property of the tool, not of the
// layout); among them (700, 200) / −1400 keeps the largest joint-limit margin
// on the tube (14°, against 9° at (900, 600)). cell_test.cc checks that every
// one of those scans is feasible with this layout.
CellLayout DualStaubliLayout() {
  CellLayout l;
  l.master_x_mm = 700;
  l.master_y_mm = 200;
  l.master_yaw_rad = kPi;
  l.slave_x_mm = -1400;
  l.slave_y_mm = 0;
  l.slave_yaw_rad = 0;
  return l;
}

Eigen::Isometry3d MeshChartFrame(const PartDimensions& part) {
  const parts::MeshChart& chart = part.mesh->chart();
  const parts::UvBounds& b = chart.bounds;
  const double u = 0.5 * (b.u_min_mm + b.u_max_mm);
  const double v = 0.5 * (b.v_min_mm + b.v_max_mm);
  Eigen::Vector3d centre_W = chart.origin_W + u * chart.e_u_W + v * chart.e_v_W;
  try {
    centre_W = part.mesh->Evaluate(u, v).p_W;
  } catch (const InvalidArgument&) {
    // A hole at the chart's centre: its plane point will do.
  }
  Eigen::Isometry3d X_WK = Eigen::Isometry3d::Identity();
  X_WK.linear().col(0) = chart.e_u_W;
  X_WK.linear().col(1) = chart.e_v_W;
  X_WK.linear().col(2) = chart.e_n_W;
  X_WK.translation() = centre_W - 0.5 * part.thickness_mm * chart.e_n_W;
  return X_WK;
}

CellModel DualStaubliPreset(const PartDimensions& part, MasterTool tool,
                            const CellLayout& layout) {
  ValidateDimensions(part);
  CellModel cell;
  cell.preset = "dual_staubli";
  cell.master = kinematics::Rx160();
  cell.slave = kinematics::Tx90Xl();
  cell.master_geometry = Rx160Geometry();
  cell.slave_geometry = Tx90XlGeometry();
  cell.master_tool_kind = tool;
  cell.master_tool = tool == MasterTool::kExtensionArm
                         ? MakeExtensionArm()
                         : MakeFlangeProbe("master_probe");
  cell.slave_tool = MakeFlangeProbe("slave_probe");
  cell.part = part;
  cell.part_geometry = MakePartGeometry(part);
  cell.X_CS = Eigen::Translation3d(layout.slave_x_mm, layout.slave_y_mm, 0) *
              Eigen::AngleAxisd(layout.slave_yaw_rad, Eigen::Vector3d::UnitZ());
  cell.X_CM =
      Eigen::Translation3d(layout.master_x_mm, layout.master_y_mm, 0) *
      Eigen::AngleAxisd(layout.master_yaw_rad, Eigen::Vector3d::UnitZ());
  cell.patch_normal_C = -Eigen::Vector3d::UnitX();
  const double t = part.thickness_mm;
  Positioner& pos = cell.positioner;
  switch (part.kind) {
    case PartKind::kSemiEnclosedBox:
      pos.name = "turntable";
      pos.X_CA = Eigen::Translation3d(0, 0, kPatchHeight - 200) *
                 Eigen::Isometry3d::Identity();
      pos.X_AW =
          Eigen::Translation3d(-0.5 * part.length_mm, -0.5 * part.width_mm, 0) *
          Eigen::Isometry3d::Identity();
      pos.track_each_point = false;
      cell.exit_direction_W = Eigen::Vector3d::UnitZ();
      break;
    case PartKind::kTube: {
      pos.name = "rotary_axis";
      const double ro = 0.5 * part.outer_diameter_mm;
      // Axis along +y_C; the section 50–300 mm from the open end is centred
      // in front of the slave.
      pos.X_CA = Eigen::Translation3d(kPatchX + ro, 0, kPatchHeight) *
                 Eigen::AngleAxisd(-0.5 * kPi, Eigen::Vector3d::UnitX());
      pos.X_AW = Eigen::Translation3d(0, 0, -(part.length_mm - 175)) *
                 Eigen::Isometry3d::Identity();
      pos.track_each_point = true;
      cell.exit_direction_W = Eigen::Vector3d::UnitZ();
      break;
    }
    case PartKind::kPlate: {
      pos.name = "turntable";
      // The plate stands on its y = 0 edge: W x → R y, W y → R z, W z → R x;
      // its centre on the axis, 200 mm above the turntable.
      Eigen::Matrix3d R_AW;
      R_AW << 0, 0, 1, 1, 0, 0, 0, 1, 0;
      const Eigen::Vector3d centre_W(0.5 * part.length_mm, 0.5 * part.width_mm,
                                     -0.5 * t);
      pos.X_AW.linear() = R_AW;
      pos.X_AW.translation() = Eigen::Vector3d(0, 0, 200) - R_AW * centre_W;
      pos.X_CA =
          Eigen::Translation3d(kPatchX + 0.5 * t, 0, kPatchHeight - 200) *
          Eigen::Isometry3d::Identity();
      pos.track_each_point = false;
      cell.exit_direction_W = Eigen::Vector3d::UnitY();
      break;
    }
    case PartKind::kMesh: {
      // A mesh part is held like the plate, which it resembles: the panels
      // of seed 000 are sheets of a few hundred mm with one scanned side.
      // The chart's axes (parts::MeshChart) are turned as the plate's W
      // axes: e_u → R y (horizontal), e_v → R z (up), e_n → R x, so the
      // turntable turns the scanned side (+e_n) to the slave and the master
      // reaches the far side with its bar pointing up (+e_v), out over the
      // part's upper edge. The surface point at the centre of the chart's
      // bounds is put where the plate's centre is, t/2 off the axis, at the
      // patch every part is presented at (kPatchX, 0, kPatchHeight): then a
      // panel of the plate's size (examples/panel.stl, 300 × 200 mm, its
      // normal within ±15° of e_n) asks of the robots what the plate's
      // scans ask, which the layout was chosen for (see DualStaubliLayout),
      // the curvature moving the points by a sagitta of tens of mm only.
      pos.name = "turntable";
      const parts::MeshChart& chart = part.mesh->chart();
      const Eigen::Vector3d centre_W = MeshChartFrame(part).translation();
      Eigen::Matrix3d R_AW;
      R_AW.row(0) = chart.e_n_W.transpose();
      R_AW.row(1) = chart.e_u_W.transpose();
      R_AW.row(2) = chart.e_v_W.transpose();
      pos.X_AW.linear() = R_AW;
      pos.X_AW.translation() = Eigen::Vector3d(0, 0, 200) - R_AW * centre_W;
      pos.X_CA =
          Eigen::Translation3d(kPatchX + 0.5 * t, 0, kPatchHeight - 200) *
          Eigen::Isometry3d::Identity();
      pos.track_each_point = false;
      cell.exit_direction_W = chart.e_v_W;
      break;
    }
  }
  return cell;
}

}  // namespace utcell::cell
