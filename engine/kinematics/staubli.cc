#include "engine/kinematics/staubli.h"

namespace utcell::kinematics {
namespace {

constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

Joints Deg(double j1, double j2, double j3, double j4, double j5, double j6) {
  Joints q;
  q << j1, j2, j3, j4, j5, j6;
  return q * kRadPerDeg;
}

OpwModel Rx160Family(const char* name, double c3_mm) {
  OpwModel m;
  m.name = name;
  m.a1_mm = 150;
  m.a2_mm = 0;
  m.b_mm = 0;
  m.c1_mm = 550;
  m.c2_mm = 825;
  m.c3_mm = c3_mm;
  m.c4_mm = 110;
  m.q_min_rad = Deg(-160, -137.5, -150, -270, -105, -270);
  m.q_max_rad = Deg(160, 137.5, 150, 270, 120, 270);
  m.max_speed_rad_per_s = Deg(200, 200, 255, 315, 360, 870);
  return m;
}

OpwModel Tx90Family(const char* name, double c2_mm, double c3_mm) {
  OpwModel m;
  m.name = name;
  m.a1_mm = 50;
  m.a2_mm = 0;
  m.b_mm = 50;
  m.c1_mm = 478;
  m.c2_mm = c2_mm;
  m.c3_mm = c3_mm;
  m.c4_mm = 100;
  m.q_min_rad = Deg(-180, -130, -145, -270, -115, -270);
  m.q_max_rad = Deg(180, 147.5, 145, 270, 140, 270);
  m.max_speed_rad_per_s = Deg(400, 350, 410, 540, 475, 760);
  return m;
}

}  // namespace

OpwModel Rx160() { return Rx160Family("RX160", 625); }
OpwModel Rx160L() { return Rx160Family("RX160L", 925); }
OpwModel Tx90Xl() { return Tx90Family("TX90XL", 650, 650); }
OpwModel Tx90L() { return Tx90Family("TX90L", 500, 550); }
OpwModel Tx90() { return Tx90Family("TX90", 425, 425); }

}  // namespace utcell::kinematics
