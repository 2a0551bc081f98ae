#pragma once

// Atan2, Acos: std::atan2's and std::acos's values, bit for bit, at less cost
// per call.
//
// The IK makes 17 to 19 atan2 and 2 acos calls per pose, and glibc's atan2 and
// acos are wrappers (errno and SVID error handling) around __ieee754_atan2 and
// __ieee754_acos, the functions that compute the values. On glibc/x86-64 those
// are also exported, as __atan2_finite and __acos_finite (GLIBC_2.15, kept for
// binaries built with -ffinite-math-only; glibc keeps every symbol version it
// has shipped), and calling them directly skips the wrapper: the same code,
// the same value, errno untouched. Elsewhere these are std::atan2, std::acos.

#include <cmath>

#if defined(__GLIBC__) && defined(__x86_64__)
#define UTCELL_KINEMATICS_LIBM_FINITE 1
// noplt (GCC): called through the GOT entry directly, not through a PLT stub
// (one jump less per call; the symbols are then bound at load time).
#if defined(__GNUC__) && !defined(__clang__)
#define UTCELL_KINEMATICS_NOPLT __attribute__((noplt))
#else
#define UTCELL_KINEMATICS_NOPLT
#endif
extern "C" double utcell_kinematics_atan2_finite(double y, double x)
    UTCELL_KINEMATICS_NOPLT;
extern "C" double utcell_kinematics_acos_finite(double x)
    UTCELL_KINEMATICS_NOPLT;
// Binds the names above to glibc's versioned symbols (they have no default
// version, so they cannot be named otherwise).
__asm__(".symver utcell_kinematics_atan2_finite,__atan2_finite@GLIBC_2.15");
__asm__(".symver utcell_kinematics_acos_finite,__acos_finite@GLIBC_2.15");
#endif

namespace utcell::kinematics {

/// std::atan2(y, x), bit for bit, including zeros, infinities and NaN; errno
/// is not set.
inline double Atan2(double y, double x) {
#ifdef UTCELL_KINEMATICS_LIBM_FINITE
  return utcell_kinematics_atan2_finite(y, x);
#else
  return std::atan2(y, x);
#endif
}

/// std::acos(x), bit for bit, for x in [−1, 1] and NaN (the wrapper only adds
/// the domain error for |x| > 1: then this is a NaN too, errno not set).
inline double Acos(double x) {
#ifdef UTCELL_KINEMATICS_LIBM_FINITE
  return utcell_kinematics_acos_finite(x);
#else
  return std::acos(x);
#endif
}

}  // namespace utcell::kinematics
