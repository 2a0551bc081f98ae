#pragma once

// Presets of the Stäubli arms of the dual-robot cell (seed 000 §4: master
// RX160, slave TX90XL) and their family members, from
// shared/reference/robots.md §1 (ROS-Industrial staubli_rx160_support /
// staubli_tx90_support descriptions). Joint values are the controllers' (all
// signs +1, offsets 0); base frame B on the base plate, J2 at height c1.

#include "engine/kinematics/opw.h"

namespace utcell::kinematics {

/// RX160: a1 150, c1 550, c2 825, c3 625, c4 110 mm. Limits ±160, ±137.5, ±150,
/// ±270, −105/+120, ±270°; speeds 200, 200, 255, 315, 360, 870 °/s.
OpwModel Rx160();
/// RX160L: as RX160 with c3 925 mm. Limits and speeds are not in robots.md: the
/// RX160's are reused.
OpwModel Rx160L();
/// TX90XL: a1 50, b 50, c1 478, c2 650, c3 650, c4 100 mm. Limits ±180,
/// −130/+147.5, ±145, ±270, −115/+140, ±270°; speeds 400, 350, 410, 540, 475,
/// 760 °/s.
OpwModel Tx90Xl();
/// TX90L: c2 500, c3 550 mm (else as TX90XL). Limits and speeds: the TX90XL's
/// reused.
OpwModel Tx90L();
/// TX90: c2 425, c3 425 mm (else as TX90XL). Limits and speeds: the TX90XL's
/// reused.
OpwModel Tx90();

}  // namespace utcell::kinematics
