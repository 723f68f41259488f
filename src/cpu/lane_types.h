// A register of lanes with ordinary operators (host only): vfloat<N>, vuint<N> and vmask<N>
// over the instructions of lane_ops.h, eight lanes in AVX2, sixteen in AVX-512. Code written
// for `float`, `uint32_t` and `bool` (the walk's pieces in device/traverse_octree.h, the
// device's one lane) runs on N lanes unchanged: each operator is one IEEE operation per lane,
// as the scalar code performs it, and select(mask, if_true, if_false) and masked(mask, x) are
// the scalar ?: (device/vec.h has their one-lane forms).
#pragma once

#if !defined(__CUDACC__) && defined(__AVX2__)
#include <cstdint>

#include "lane_ops.h"
#include "octrace/device/vec.h"

namespace octrace {
OCTRACE_ISA_BEGIN
namespace lanes {

template <class W>
struct Mask {
  typename W::M m;
  /// Lane l's verdict in bit l.
  int bits() const { return W::bits(m); }
  static Mask of_bits(int b) { return {W::mask(b)}; }
  friend Mask operator&(Mask a, Mask b) { return {W::both(a.m, b.m)}; }
  friend Mask operator|(Mask a, Mask b) { return {W::either(a.m, b.m)}; }
  friend Mask operator!(Mask a) { return {W::invert(a.m)}; }
};

template <class W>
struct Float {
  typename W::F v;
  Float() = default;
  Float(float x) : v(W::f(x)) {}  // NOLINT: broadcasts, as a scalar mixes with a float
  explicit Float(typename W::F x) : v(x) {}
  static Float load(const float* p) { return Float(W::load(p)); }
  void store(float* p) const { W::store(p, v); }
  friend Float operator+(Float a, Float b) { return Float(W::add(a.v, b.v)); }
  friend Float operator-(Float a, Float b) { return Float(W::sub(a.v, b.v)); }
  friend Float operator*(Float a, Float b) { return Float(W::mul(a.v, b.v)); }
  friend Float operator/(Float a, Float b) { return Float(W::div(a.v, b.v)); }
  /// |a| with the sign bit cleared. abs_f() keeps -0 as -0; no result of the walk depends on
  /// the sign of a zero magnitude (it is compared, or 0 * 4e-7 + 1e-30 is 1e-30).
  friend Float abs_f(Float a) { return Float(W::magnitude(a.v)); }
  friend Mask<W> operator<(Float a, Float b) { return {W::template compare<_CMP_LT_OQ>(a.v, b.v)}; }
  friend Mask<W> operator>(Float a, Float b) { return {W::template compare<_CMP_GT_OQ>(a.v, b.v)}; }
  /// a < b ? a : b and a > b ? a : b, as min_f and max_f (vec.h): MINPS and MAXPS exactly.
  friend Float min_f(Float a, Float b) { return Float(W::min(a.v, b.v)); }
  friend Float max_f(Float a, Float b) { return Float(W::max(a.v, b.v)); }
};

template <class W>
struct Uint {
  typename W::I v;
  Uint() = default;
  Uint(uint32_t x) : v(W::u(x)) {}  // NOLINT: broadcasts
  explicit Uint(typename W::I x) : v(x) {}
  static Uint load(const uint32_t* p) { return Uint(W::load(p)); }
  void store(uint32_t* p) const { W::store(p, v); }
  friend Uint operator+(Uint a, Uint b) { return Uint(W::add(a.v, b.v)); }
  friend Uint operator-(Uint a, Uint b) { return Uint(W::sub(a.v, b.v)); }
  friend Uint operator*(Uint a, Uint b) { return Uint(W::mul(a.v, b.v)); }
  friend Uint operator&(Uint a, Uint b) { return Uint(W::bit_and(a.v, b.v)); }
  friend Uint operator|(Uint a, Uint b) { return Uint(W::bit_or(a.v, b.v)); }
  friend Uint operator>>(Uint a, Uint by) { return Uint(W::shift_right(a.v, by.v)); }
  friend Uint operator<<(Uint a, Uint by) { return Uint(W::shift_left(a.v, by.v)); }
  friend Uint operator>>(Uint a, int by) { return Uint(W::shift_right(a.v, by)); }
  friend Uint operator<<(Uint a, int by) { return Uint(W::shift_left(a.v, by)); }
  friend Mask<W> operator==(Uint a, Uint b) { return {W::equal(a.v, b.v)}; }
};

template <class W>
Float<W> select(Mask<W> m, Float<W> if_true, Float<W> if_false) {
  return Float<W>(W::select(m.m, if_false.v, if_true.v));
}
template <class W>
Uint<W> select(Mask<W> m, Uint<W> if_true, Uint<W> if_false) {
  return Uint<W>(W::blend(m.m, if_false.v, if_true.v));
}
/// x[axis] in each lane.
template <class W>
Float<W> on_axis(const Float<W> x[3], Uint<W> axis) {
  return select(axis == Uint<W>(0u), x[0], select(axis == Uint<W>(1u), x[1], x[2]));
}
/// The axis after `a`, cyclically, in each lane.
template <class W>
Uint<W> next_axis(Uint<W> a) {
  return select(a == Uint<W>(2u), Uint<W>(0u), a + Uint<W>(1u));
}
/// Truncated toward zero, for 0 <= x < 2^31 (a signed conversion).
template <class W>
Uint<W> to_uint(Float<W> x) {
  return Uint<W>(W::truncate(x.v));
}
/// As a float, for 0 <= x < 2^31 (a signed conversion).
template <class W>
Float<W> to_float(Uint<W> x) {
  return Float<W>(W::to_float(x.v));
}
/// The floats whose bits are x.
template <class W>
Float<W> bits_to_float(Uint<W> x) {
  return Float<W>(W::bits_to_float(x.v));
}
template <class W>
Uint<W> min_u(Uint<W> a, Uint<W> b) {
  return Uint<W>(W::min(a.v, b.v));
}
/// x where m, else 0 (one AND in AVX2, one masked move in AVX-512).
template <class W>
Uint<W> masked(Mask<W> m, Uint<W> x) {
  return Uint<W>(W::where(m.m, x.v));
}
/// base[at] in the lanes of `m`, 0 in the others.
template <class W>
Float<W> gather(Mask<W> m, const float* base, Uint<W> at) {
  return Float<W>(W::gather(m.m, base, at.v));
}
template <class W>
Uint<W> gather(Mask<W> m, const uint32_t* base, Uint<W> at) {
  return Uint<W>(W::gather(m.m, reinterpret_cast<const int*>(base), at.v));
}

/// Words [0, K) of the record at base + at in each lane of m (0 in the others): word k in
/// out[k], as K gathers of base + k would give them (W::load_rows).
template <int K, class W>
void load_records(Mask<W> m, const uint32_t* base, Uint<W> at, Uint<W> (&out)[K]) {
  static_assert(K <= 8, "a transpose of eight words");
  typename W::I field[8];
  W::load_rows(m.m, reinterpret_cast<const int*>(base), at.v, K, field);
  for (int k = 0; k < K; ++k) out[k] = Uint<W>(field[k]);
}

/// The ISA's lanes by width: Ops8 (AVX2), Ops16 (AVX-512).
template <int N>
struct OpsOf;
template <>
struct OpsOf<8> {
  using type = Ops8;
};
#if OCTRACE_LANES16
template <>
struct OpsOf<16> {
  using type = Ops16;
};
#endif

}  // namespace lanes

template <int N>
using vfloat = lanes::Float<typename lanes::OpsOf<N>::type>;
template <int N>
using vuint = lanes::Uint<typename lanes::OpsOf<N>::type>;
template <int N>
using vmask = lanes::Mask<typename lanes::OpsOf<N>::type>;

OCTRACE_ISA_END
}  // namespace octrace

#endif
