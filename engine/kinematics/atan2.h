#pragma once

// Atan2: std::atan2's value, bit for bit, at less cost per call.
//
// The IK makes 17 to 19 atan2 calls per pose, and glibc's atan2 is a wrapper
// (errno on underflow, SVID error handling) around __ieee754_atan2, the
// function that computes the value. On glibc/x86-64 that function is also
// exported, as __atan2_finite (GLIBC_2.15, kept for binaries built with
// -ffinite-math-only; glibc keeps every symbol version it has shipped), and
// calling it directly skips the wrapper: the same code, the same value for
// every argument, errno untouched. Elsewhere Atan2 is std::atan2.

#include <cmath>

#if defined(__GLIBC__) && defined(__x86_64__)
#define UTCELL_KINEMATICS_ATAN2_FINITE 1
extern "C" double utcell_kinematics_atan2_finite(double y, double x);
// Binds the name above to glibc's versioned symbol (it has no default version,
// so it cannot be named otherwise).
__asm__(".symver utcell_kinematics_atan2_finite,__atan2_finite@GLIBC_2.15");
#endif

namespace utcell::kinematics {

/// std::atan2(y, x), bit for bit, including zeros, infinities and NaN; errno
/// is not set.
inline double Atan2(double y, double x) {
#ifdef UTCELL_KINEMATICS_ATAN2_FINITE
  return utcell_kinematics_atan2_finite(y, x);
#else
  return std::atan2(y, x);
#endif
}

}  // namespace utcell::kinematics
