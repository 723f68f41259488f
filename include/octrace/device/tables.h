// The two lookup tables of the leaf-to-leaf walk (paper §4.2.1 eq. 7 and §4.2.2 eq. 10),
// generated at compile time from the geometry below instead of typed in, because the paper's
// numbering (its Figure 4) was lost.
//
// Numbering used throughout octrace (all in the octree's local frame, root = [0,1]^3):
//   axis   a in {0,1,2} = x,y,z; the two others are b = (a+1)%3 and c = (a+2)%3 (cyclic).
//   face   f = 2a + side, side 0 = the low (-) face, 1 = the high (+) face:
//          0:-x 1:+x 2:-y 3:+y 4:-z 5:+z.
//   corner k = sum over axes of (1 << a) when the corner is on the high side of axis a.
//          The exit corner of a ray is the corner named by the signs of its direction.
//   quadrant of a face split into four: q = hb + 2 hc, with hb (hc) = 1 for the upper half
//          along b (c). A face's four neighbors are stored in quadrant order, sixteen as
//          4q + s with s the quadrant of quadrant q (the 4:1 balance, octree_view.h).
#pragma once
#include <cstdint>

#include "config.h"

namespace octrace {
OCTRACE_ISA_BEGIN
namespace tables {

/// Exit face of a box, indexed [exit corner][Plücker sign bits].
///
/// For the exit corner C and r = o - C, bit c of the index is set when (r x d)_c > 0: the
/// orientation of the ray against the box edge through C parallel to axis c (paper eqs. 4-6).
/// With t_a = -r_a / d_a the distance to the exit plane of axis a, multiplying
/// t_{c+1} < t_{c+2} by d_{c+1} d_{c+2} shows
///     t_{c+1} < t_{c+2}  <=>  (r x d)_c * s_{c+1} * s_{c+2} > 0,
/// so each bit compares two exit distances, and axis a is the exit axis when t_a is below both
/// others. Two of the eight patterns are cyclic (t_x < t_y < t_z < t_x): only a ray through the
/// corner itself, up to rounding, produces them, and any of the three faces is then correct;
/// the table gives the x face.
constexpr int exit_face_of(int corner, int bits) {
  bool less[3] = {};  // less[c]: t_{c+1} < t_{c+2}
  for (int c = 0; c < 3; ++c) {
    const bool s1 = (corner >> ((c + 1) % 3)) & 1, s2 = (corner >> ((c + 2) % 3)) & 1;
    less[c] = (((bits >> c) & 1) != 0) != (s1 != s2);
  }
  for (int a = 0; a < 3; ++a) {
    const bool below_next = less[(a + 2) % 3];   // t_a < t_{a+1}
    const bool below_prev = !less[(a + 1) % 3];  // t_a < t_{a+2}
    if (below_next && below_prev) return 2 * a + ((corner >> a) & 1);
  }
  return 2 * 0 + (corner & 1);
}

/// Quadrant of the exit face the ray crosses, indexed [exit face][two sign bits].
///
/// With M the center of the face (axis a, side s_a) and r = o - M, the ray meets the face's
/// plane at p with p_c - M_c = (r x d)_b / d_a and p_b - M_b = -(r x d)_c / d_a (paper §4.2.2:
/// the signs against the two median lines of the face). Bit 0 of the index is (r x d)_b > 0,
/// bit 1 is (r x d)_c > 0; a zero product (the ray crosses a median line) picks a quadrant
/// whose closed box contains the crossing point, which is all the walk needs.
constexpr int quadrant_of(int face, int bits) {
  const bool high = face & 1;  // the exit face is on the high side iff d_a > 0
  const bool pb = bits & 1, pc = (bits >> 1) & 1;
  const int hb = high ? !pc : pc;  // p_b > M_b  <=>  -(r x d)_c * s_a > 0
  const int hc = high ? pb : !pb;  // p_c > M_c  <=>   (r x d)_b * s_a > 0
  return hb + 2 * hc;
}

struct ExitTable {
  uint8_t face[8][8];
};
struct QuadrantTable {
  uint8_t quadrant[6][4];
};

constexpr ExitTable make_exit_table() {
  ExitTable t{};
  for (int k = 0; k < 8; ++k)
    for (int bits = 0; bits < 8; ++bits) t.face[k][bits] = static_cast<uint8_t>(exit_face_of(k, bits));
  return t;
}
constexpr QuadrantTable make_quadrant_table() {
  QuadrantTable t{};
  for (int f = 0; f < 6; ++f)
    for (int bits = 0; bits < 4; ++bits) t.quadrant[f][bits] = static_cast<uint8_t>(quadrant_of(f, bits));
  return t;
}

inline constexpr ExitTable kExit = make_exit_table();
inline constexpr QuadrantTable kQuadrant = make_quadrant_table();
#if defined(__CUDACC__)
// Device copies in constant memory (§4.2.1: "one lookup in constant memory"), declared here and
// defined once, with their values, in cuda/tables.cu: device code that includes these headers
// is compiled with relocatable device code (-rdc=true, CMake's CUDA_SEPARABLE_COMPILATION) and
// linked with that file. (Defined in the header, every second .cu file was a second
// definition: nvlink "Multiple definition of kExitDevice".)
extern __constant__ ExitTable kExitDevice;
extern __constant__ QuadrantTable kQuadrantDevice;
#endif

// Device code reads the constant-memory copy, host code the constexpr one.
#if defined(__CUDA_ARCH__)
#define OCTRACE_TABLE(name) name##Device
#else
#define OCTRACE_TABLE(name) name
#endif

OCTRACE_HD inline int exit_face(int corner, int bits) { return OCTRACE_TABLE(kExit).face[corner][bits]; }
OCTRACE_HD inline int exit_quadrant(int face, int bits) { return OCTRACE_TABLE(kQuadrant).quadrant[face][bits]; }

// Every exit face lies on the side of the direction's sign: the walk only moves forward.
static_assert([] {
  for (int k = 0; k < 8; ++k)
    for (int bits = 0; bits < 8; ++bits) {
      const int f = exit_face_of(k, bits);
      if ((f & 1) != ((k >> (f / 2)) & 1)) return false;
    }
  return true;
}());

}  // namespace tables
OCTRACE_ISA_END
}  // namespace octrace
