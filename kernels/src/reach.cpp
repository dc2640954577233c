#include "umbra/kernels/reach.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#if defined(__AVX__)
#include <immintrin.h>
#endif

namespace umbra::kernels {
namespace {
inline bool bit(const std::uint64_t* b, int c) { return (b[c / 64] >> (c % 64)) & 1u; }

// Explicit SIMD over columns with GCC's vector extensions (GCC and Clang):
// the rows are short, and GCC at -O2 (very cheap cost model) leaves loops
// that need an epilogue scalar. 8 floats per vector; the tails are scalar.
// Only max and min combine lanes: the results do not depend on the width.
using v8f = float __attribute__((vector_size(32)));
constexpr int kW = 8;
inline v8f load(const float* p) {
  v8f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, v8f v) { std::memcpy(p, &v, sizeof v); }
// b where b > a, else a: a NaN in b (from -inf - -inf) keeps a. Where AVX
// has it, the max instruction (that very rule: its second operand unless
// the first is greater); GCC turns the select into a compare and a blend
// in some places, three times the latency on the sweep's chain.
inline v8f vmax(v8f a, v8f b) {
#if defined(__AVX__)
  return reinterpret_cast<v8f>(_mm256_max_ps(reinterpret_cast<__m256>(b), reinterpret_cast<__m256>(a)));
#else
  return b > a ? b : a;
#endif
}
inline float hmax(v8f v) {
  float m = v[0];
  for (int k = 1; k < kW; ++k) m = std::max(m, v[k]);
  return m;
}
inline float hmin(v8f v) {
  float m = v[0];
  for (int k = 1; k < kW; ++k) m = std::min(m, v[k]);
  return m;
}
constexpr v8f kIota = {0, 1, 2, 3, 4, 5, 6, 7};
// Lane masks of bitsets: lane k is bit c + k (c a multiple of kW).
using v8i = std::int32_t __attribute__((vector_size(32)));
constexpr v8i kLaneBit = {1, 2, 4, 8, 16, 32, 64, 128};
constexpr std::uint64_t kByte = 0xff;
inline v8i lane_bits(const std::uint64_t* b, int c) {
  const auto byte = static_cast<std::int32_t>((b[c / 64] >> (c % 64)) & kByte);
  return (byte + v8i{}) & kLaneBit;
}
// Lane k's mask (all bits set or none) as bit k: one movemask where AVX has
// it, else lane by lane.
inline std::uint32_t pack_byte(v8i mask) {
#if defined(__AVX__)
  return static_cast<std::uint32_t>(_mm256_movemask_ps(reinterpret_cast<__m256>(mask)));
#else
  const v8i bits = mask & kLaneBit;
  std::uint32_t out = 0;
  for (int k = 0; k < kW; ++k) out |= static_cast<std::uint32_t>(bits[k]);
  return out;
#endif
}

// Lane k: a[idx[k]] (idx in [0, kW)); shuffle2: lane k of a and b joined,
// a[idx[k]] or b[idx[k] - kW] (idx in [0, 2 kW)). GCC's __builtin_shuffle
// takes any index vector; Clang's __builtin_shufflevector only constants,
// so Clang builds (the fuzzers) permute by AVX2's vpermps, or lane by lane.
inline v8f shuffle1(v8f a, v8i idx) {
#if !defined(__clang__)
  return __builtin_shuffle(a, idx);
#elif defined(__AVX2__)
  return reinterpret_cast<v8f>(_mm256_permutevar8x32_ps(reinterpret_cast<__m256>(a), reinterpret_cast<__m256i>(idx)));
#else
  v8f r;
  for (int k = 0; k < kW; ++k) r[k] = a[idx[k] & (kW - 1)];
  return r;
#endif
}
inline v8f shuffle2(v8f a, v8f b, v8i idx) {
#if !defined(__clang__)
  return __builtin_shuffle(a, b, idx);
#else
  const v8i lane = idx & (kW - 1);
  return (idx & kW) != 0 ? shuffle1(b, lane) : shuffle1(a, lane);
#endif
}

// dst[c] = max(dst[c], src[c + offset] - cost(c)) for c in [lo, hi), cost(c)
// = cost0 + cost1 * c; returns the largest rise (0 when none).
float max_into(float* __restrict dst, const float* __restrict src, int offset, int lo, int hi, float cost0,
               float cost1) {
  v8f rise = {};
  int c = lo;
  for (; c + kW <= hi; c += kW) {
    const v8f cand = load(src + c + offset) - (cost0 + cost1 * (kIota + static_cast<float>(c)));
    const v8f d = load(dst + c);
    rise = vmax(rise, cand - d);
    store(dst + c, vmax(d, cand));
  }
  float r = hmax(rise);
  for (; c < hi; ++c) {
    const float cand = src[c + offset] - (cost0 + cost1 * static_cast<float>(c));
    if (cand > dst[c]) r = std::max(r, cand - dst[c]), dst[c] = cand;
  }
  return r;
}

// The fused row's passes (reach_row): each is dst[c] = vmax(dst[c], src[c +
// offset] - cost(c)) over [lo, hi), the same expression as max_into, without
// tracking the rise and without a branch per column. The tail is scalar, not
// an overlapping vector: a vector load across the vector just stored misses
// store-to-load forwarding (measured slower on BM_ReachSweep).
inline float cost_at(float cost0, float cost1, int c) { return cost0 + cost1 * static_cast<float>(c); }
inline void take_vector(float* __restrict dst, const float* __restrict src, int offset, int c, float cost0,
                        float cost1) {
  const v8f cand = load(src + c + offset) - (cost0 + cost1 * (kIota + static_cast<float>(c)));
  store(dst + c, vmax(load(dst + c), cand));
}
inline void take(float* __restrict dst, const float* __restrict src, int offset, int lo, int hi, float cost0,
                 float cost1) {
  if (hi - lo < kW) {
    for (int c = lo; c < hi; ++c) {
      const float cand = src[c + offset] - cost_at(cost0, cost1, c);
      dst[c] = cand > dst[c] ? cand : dst[c];
    }
    return;
  }
  int c = lo;
  for (; c + kW <= hi; c += kW) take_vector(dst, src, offset, c, cost0, cost1);
  for (; c < hi; ++c) {
    const float cand = src[c + offset] - cost_at(cost0, cost1, c);
    dst[c] = cand > dst[c] ? cand : dst[c];
  }
}
// reach_floor's pass (idempotent as well: a dropped value stays dropped).
inline void floor_vector(float* v, int c, float floor_s, v8f& hi, v8f& lo) {
  v8f x = load(v + c);
  x = x < floor_s ? kNoReach + v8f{} : x;
  store(v + c, x);
  hi = vmax(hi, x);
  lo = x < lo ? x : lo;
}
// out = v (cols each) without a library call per row: a copy is idempotent,
// so the last vector may overlap the one before it.
inline void copy_row(const float* __restrict v, float* __restrict out, int cols) {
  if (cols < kW) {
    for (int c = 0; c < cols; ++c) out[c] = v[c];
    return;
  }
  int c = 0;
  for (; c + kW <= cols; c += kW) store(out + c, load(v + c));
  if (c < cols) store(out + cols - kW, load(v + cols - kW));
}
// Whether any of v rose above was (cols each): every pass only raises.
bool any_above(const float* v, const float* was, int cols) {
  bool up = false;
  for (int c = 0; c < cols; ++c) up |= v[c] > was[c];
  return up;
}

// The register path of reach_row (reach_row_in_registers): a row of up to
// kMaxRegs vectors is held in registers from its load to its store, the
// shifted views that the stencil and the lateral passes take are lane
// shuffles of those registers, not loads across vectors just stored (which
// miss store-to-load forwarding). Lanes at and past cols hold kNoReach, so
// every pass runs over whole vectors with the same candidates per cell as
// take's [lo, hi) (a kNoReach source gives a kNoReach or NaN candidate,
// which vmax ignores). A row is loaded and stored as its whole vectors and
// the vector that ends at cols (rows of at least kW columns): all inside
// the row, so no other lane's cells are touched.
constexpr int kMaxRegs = 4;       // rows of up to 32 columns
constexpr int kMaxRegOffset = 2;  // stencil offsets the register path shuffles
constexpr v8i kIotaI = {0, 1, 2, 3, 4, 5, 6, 7};
constexpr v8f kNone = {kNoReach, kNoReach, kNoReach, kNoReach, kNoReach, kNoReach, kNoReach, kNoReach};

// The register path's vector: 8 floats, or where AVX-512 has them 16 (a
// row of 9 to 16 columns in one register; the sweep is bound by its
// instructions per row, and this halves them). The same lanes take the same
// expressions at either width, so the bits do not depend on it.
template <class V>
struct Simd;
template <>
struct Simd<v8f> {
  using I = v8i;
  static constexpr int W = kW;
  static constexpr v8f iota = kIota, none = kNone;
  static constexpr v8i iota_i = kIotaI;
};
#if defined(__AVX512F__)
using v16f = float __attribute__((vector_size(64)));
using v16i = std::int32_t __attribute__((vector_size(64)));
template <>
struct Simd<v16f> {
  using I = v16i;
  static constexpr int W = 2 * kW;
  static constexpr v16f iota = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  static constexpr v16f none = {kNoReach, kNoReach, kNoReach, kNoReach, kNoReach, kNoReach, kNoReach, kNoReach,
                                kNoReach, kNoReach, kNoReach, kNoReach, kNoReach, kNoReach, kNoReach, kNoReach};
  static constexpr v16i iota_i = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
};
// As vmax of v8f. (The masked form with every lane set is the same
// instruction; GCC 12's _mm512_max_ps warns of its undefined pass-through.)
constexpr __mmask16 kAllLanes16 = 0xffff;
inline v16f vmax(v16f a, v16f b) {
  return reinterpret_cast<v16f>(
      _mm512_maskz_max_ps(kAllLanes16, reinterpret_cast<__m512>(b), reinterpret_cast<__m512>(a)));
}
inline v16f shuffle1(v16f a, v16i idx) {
#if !defined(__clang__)
  return __builtin_shuffle(a, idx);
#else
  return reinterpret_cast<v16f>(_mm512_permutexvar_ps(reinterpret_cast<__m512i>(idx), reinterpret_cast<__m512>(a)));
#endif
}
inline v16f shuffle2(v16f a, v16f b, v16i idx) {
#if !defined(__clang__)
  return __builtin_shuffle(a, b, idx);
#else
  return reinterpret_cast<v16f>(
      _mm512_permutex2var_ps(reinterpret_cast<__m512>(a), reinterpret_cast<__m512i>(idx), reinterpret_cast<__m512>(b)));
#endif
}
inline bool any_lane(v16i m) {
  const __m512i x = reinterpret_cast<__m512i>(m);
  return _mm512_test_epi32_mask(x, x) != 0;
}
inline bool all_lanes(v16i m) { return !any_lane(~m); }
// Lanes 0-7 and 8-15 of a row of 8 to 16 columns from two 8-float vectors
// inside it (the first and the one ending at cols), and back.
inline v16f join_halves(v8f lo, v8f hi, int cols) {
  const v16f both = __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const v16i at = Simd<v16f>::iota_i, from = at < kW ? at : at + (2 * kW - cols);  // hi lane k: cell cols - kW + k
  return at < cols ? shuffle1(both, from) : Simd<v16f>::none;
}
inline v8f low_half(v16f v) { return __builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7); }
#endif
template <class V>
using Mask = typename Simd<V>::I;

template <class V>
inline V load_vec(const float* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class V>
inline void store_vec(float* p, V v) {
  std::memcpy(p, &v, sizeof v);
}
// Cells [W * (n - 1), cols) of a row of n vectors are in its last vector.
template <class V = v8f>
inline int last_count(int cols, int n) {
  return cols - Simd<V>::W * (n - 1);
}
template <class V, int N>
inline void load_regs(const float* p, int cols, V (&x)[N]) {
  using S = Simd<V>;
#if defined(__AVX512F__)
  if constexpr (S::W > kW && N == 1) {  // 8 to 16 columns
    x[0] = join_halves(load(p), load(p + cols - kW), cols);
    return;
  }
#endif
#pragma GCC unroll 4
  for (int i = 0; i < N - 1; ++i) x[i] = load_vec<V>(p + S::W * i);
  const int rem = last_count<V>(cols, N);
  const V moved = shuffle1(load_vec<V>(p + cols - S::W), S::iota_i + (S::W - rem));  // lane j: cell W (N-1) + j
  x[N - 1] = S::iota_i < rem ? moved : S::none;
}
template <class V, int N>
inline void store_regs(float* p, int cols, const V (&x)[N]) {
  using S = Simd<V>;
#if defined(__AVX512F__)
  if constexpr (S::W > kW && N == 1) {  // 8 to 16 columns: the halves as load_regs took them
    store(p, low_half(x[0]));
    store(p + cols - kW, low_half(shuffle1(x[0], S::iota_i + (cols - kW))));
    return;
  }
#endif
#pragma GCC unroll 4
  for (int i = 0; i < N - 1; ++i) store_vec(p + S::W * i, x[i]);
  if constexpr (N == 1) {
    store_vec(p, x[0]);  // cols == W
  } else {
    const int rem = last_count<V>(cols, N);  // lane k of the vector ending at cols: cell W (N-2) + rem + k
    store_vec(p + cols - S::W, shuffle2(x[N - 2], x[N - 1], S::iota_i + rem));
  }
}
// Lane j: cell W i + O of x (kNoReach outside the row's vectors).
template <int O, class V, int N>
inline V cells_at(const V (&x)[N], int i) {
  constexpr int W = Simd<V>::W;
  constexpr int q = O >= 0 ? O / W : -((W - 1 - O) / W), m = O - W * q;
  const int a = i + q, b = a + 1;
  const V lo = a >= 0 && a < N ? x[a] : Simd<V>::none;
  if constexpr (m == 0) return lo;
  const V hi = b >= 0 && b < N ? x[b] : Simd<V>::none;
  return shuffle2(lo, hi, Simd<V>::iota_i + m);
}
// Cost cost0 + cost1 * c of the cells of vector i.
template <class V>
inline V cost_vec(float cost0, float cost1, int i) {
  return cost0 + cost1 * (Simd<V>::iota + static_cast<float>(Simd<V>::W * i));
}
// take over the whole row: x[c] = vmax(x[c], src[c + O] - cost(c)).
template <int O, class V, int N>
inline void take_regs(V (&x)[N], const V (&src)[N], float cost0, float cost1) {
#pragma GCC unroll 4
  for (int i = 0; i < N; ++i) x[i] = vmax(x[i], cells_at<O>(src, i) - cost_vec<V>(cost0, cost1, i));
}
template <class V, int N>
inline void take_offset(V (&x)[N], const V (&src)[N], int offset, float cost0, float cost1) {
  switch (offset) {
    case -2: return take_regs<-2>(x, src, cost0, cost1);
    case -1: return take_regs<-1>(x, src, cost0, cost1);
    case 0: return take_regs<0>(x, src, cost0, cost1);
    case 1: return take_regs<1>(x, src, cost0, cost1);
    default: return take_regs<2>(x, src, cost0, cost1);
  }
}
// One lateral doubling pass (shift S): from the left, then from the right,
// both from the row as it was before the pass; lanes past cols reset.
template <int S, class V, int N>
inline void lateral_regs(V (&x)[N], int cols, float step_s) {
  if (S >= cols) return;
  const float cost = step_s * static_cast<float>(S);
  V copy[N];
#pragma GCC unroll 4
  for (int i = 0; i < N; ++i) copy[i] = x[i];
  take_regs<-S>(x, copy, cost, 0.0f);
  take_regs<S>(x, copy, cost, 0.0f);
  x[N - 1] = Simd<V>::iota_i < last_count<V>(cols, N) ? x[N - 1] : Simd<V>::none;
}
// Whether any lane / every lane of a mask is set: one test where AVX has it.
inline bool any_lane(v8i m) {
#if defined(__AVX__)
  const __m256i x = reinterpret_cast<__m256i>(m);
  return !_mm256_testz_si256(x, x);
#else
  bool r = false;
  for (int k = 0; k < kW; ++k) r |= m[k] != 0;
  return r;
#endif
}
inline bool all_lanes(v8i m) { return !any_lane(~m); }
// Whether reach_row can take the register path: rows of kW to kW *
// kMaxRegs columns with stencil offsets that take_offset shuffles.
bool fits_registers(const ReachSources& in, int cols) {
  if (cols < kW || cols > kW * kMaxRegs) return false;
  for (int s = 0; s < in.count; ++s)
    if (in.offset[s] < -kMaxRegOffset || in.offset[s] > kMaxRegOffset) return false;
  return true;
}

// A row of reach_row's register path between its phases: the budgets, the
// budgets after the add (for the rise) and the lanes of the last vector that
// lie in the row.
template <class V, int N>
struct RegRow {
  V x[N], was[N];
  Mask<V> last;
};
// Phase (1): load and add.
template <class V, int N>
[[gnu::always_inline]] inline void row_begin(RegRow<V, N>& a, const float* v, int cols, float add_s) {
  load_regs(v, cols, a.x);
  a.last = Simd<V>::iota_i < last_count<V>(cols, N);
  if (add_s > 0)  // adding 0 would turn -0 into +0
#pragma GCC unroll 4
    for (int i = 0; i < N; ++i) a.x[i] += add_s;
#pragma GCC unroll 4
  for (int i = 0; i < N; ++i) a.was[i] = a.x[i];
}
// The chamfer stencil's candidates (kChamferStencil, reach_sweep) as a tree of
// maxima: the row two back and the row's own budgets first (they are ready
// early), the five from the row before, which the sweep waits for, in two
// levels. The maximum of the same candidates as the plain calls' chain: max
// is exact, so the order cannot change a value (budgets hold no NaN and no
// negative zero: sums and differences of positive zeros give +0).
template <class V, int N>
[[gnu::always_inline]] inline void chamfer_regs(V (&x)[N], const V (&near)[N], const V (&far)[N], const float* k) {
  auto cand = [&](auto offset, const V(&src)[N], int i, int s) {
    constexpr int O = decltype(offset)::value;
    return cells_at<O>(src, i) - cost_vec<V>(k[2 * s], k[2 * s + 1], i);
  };
  using M2 = std::integral_constant<int, -2>;
  using M1 = std::integral_constant<int, -1>;
  using Z = std::integral_constant<int, 0>;
  using P1 = std::integral_constant<int, 1>;
  using P2 = std::integral_constant<int, 2>;
#pragma GCC unroll 4
  for (int i = 0; i < N; ++i) {
    const V early = vmax(x[i], vmax(cand(M1{}, far, i, 5), cand(P1{}, far, i, 6)));
    const V a = vmax(cand(M2{}, near, i, 0), cand(M1{}, near, i, 1));
    const V b = vmax(cand(Z{}, near, i, 2), cand(P1{}, near, i, 3));
    x[i] = vmax(vmax(early, cand(P2{}, near, i, 4)), vmax(a, b));
  }
}
// Phase (2): the stencil rows, each source row loaded once for its steps.
template <class V, int N>
[[gnu::always_inline]] inline void row_stencil(RegRow<V, N>& a, const ReachSources& in, int cols) {
  V src[N];
  const float* loaded = nullptr;
  for (int s = 0; s < in.count; ++s) {
    if (in.row[s] == nullptr) continue;
    if (in.row[s] != loaded) load_regs(loaded = in.row[s], cols, src);
    take_offset(a.x, src, in.offset[s], in.cost[2 * s], in.cost[2 * s + 1]);
  }
  a.x[N - 1] = a.last ? a.x[N - 1] : Simd<V>::none;
}
// The lateral doubling's levels S and 2 S in one (radix 4): every cell takes
// the row shifted by S, 2 S and 3 S each way, less fl(S step) for S, fl(2 S
// step) for 2 S and both in turn for 3 S: the candidates and roundings of the
// two doubling levels, less those that go one way and come back (those cost
// at least 2 fl(S step) more than a candidate here, so they never decide the
// maximum). One dependent level instead of two: the row's chain is the
// sweep's bound (rows wait for each other), not the instruction count.
template <int S, class V, int N>
inline void lateral_radix4(V (&x)[N], V c1, V c2) {
  V y[N];
#pragma GCC unroll 4
  for (int i = 0; i < N; ++i) {
    const V near = vmax(cells_at<-S>(x, i), cells_at<S>(x, i)) - c1;
    const V mid = vmax(cells_at<-2 * S>(x, i), cells_at<2 * S>(x, i)) - c2;
    const V far = (vmax(cells_at<-3 * S>(x, i), cells_at<3 * S>(x, i)) - c1) - c2;
    y[i] = vmax(vmax(x[i], near), vmax(mid, far));
  }
#pragma GCC unroll 4
  for (int i = 0; i < N; ++i) x[i] = y[i];
}
// Phase (3): the lateral doubling (shifts below cols <= 32) as radix-4
// levels (1, 2, 3 then 4, 8, 12) and a last doubling level for rows over 16.
// Lanes past cols take values from the row between levels; only paths that
// leave the row and come back can read them, and those never decide. The
// levels' costs fl(S step) by doubling the step (exact, as the products
// by powers of two are), from one broadcast load: no per-row scalar
// products and register broadcasts, which take the vector pipes.
template <class V, int N>
[[gnu::always_inline]] inline void row_lateral(RegRow<V, N>& a, int cols, const float* lateral_s) {
  const V c1 = *lateral_s + V{}, c2 = c1 + c1, c4 = c2 + c2, c8 = c4 + c4;
  lateral_radix4<1>(a.x, c1, c2);
  if (cols > 4) lateral_radix4<4>(a.x, c4, c8);
  a.x[N - 1] = a.last ? a.x[N - 1] : Simd<V>::none;
  lateral_regs<16>(a.x, cols, *lateral_s);
}
// Phase (4): the rise against phase 1 (kRises; a whole sweep does not use
// it), floor and kind, then one store.
template <bool kRises, class V, int N>
[[gnu::always_inline]] inline ReachRow row_end(RegRow<V, N>& a, float* v, int cols, float floor_s, float top) {
  Mask<V> up = {}, any = {}, all_top = ~Mask<V>{};
#pragma GCC unroll 4
  for (int i = 0; i < N; ++i) {
    if constexpr (kRises) up |= a.x[i] > a.was[i];
    a.x[i] = a.x[i] < floor_s ? Simd<V>::none : a.x[i];
    any |= a.x[i] != kNoReach;
    all_top &= i < N - 1 ? a.x[i] >= top : (a.x[i] >= top) | ~a.last;  // lanes past cols do not count
  }
  store_regs(v, cols, a.x);
  const bool rose = kRises && any_lane(up), full = all_lanes(all_top);
  return {rose, full ? RowKind::full : any_lane(any) ? RowKind::mixed : RowKind::none};
}
#if defined(__AVX512F__)
// The same for one 16-float register, on mask registers: the comparisons
// as the vector extension's (ordered, but != unordered), without turning
// each mask into a vector and back.
template <bool kRises>
[[gnu::always_inline]] inline ReachRow row_end(RegRow<v16f, 1>& a, float* v, int cols, float floor_s, float top) {
  const auto x = reinterpret_cast<__m512>(a.x[0]), none = reinterpret_cast<__m512>(Simd<v16f>::none);
  const auto last = reinterpret_cast<__m512i>(a.last);
  const __mmask16 in_row = _mm512_test_epi32_mask(last, last);
  const bool rose = kRises && _mm512_cmp_ps_mask(x, reinterpret_cast<__m512>(a.was[0]), _CMP_GT_OQ) != 0;
  const __m512 y = _mm512_mask_mov_ps(x, _mm512_cmp_ps_mask(x, _mm512_set1_ps(floor_s), _CMP_LT_OQ), none);
  a.x[0] = reinterpret_cast<v16f>(y);
  store_regs(v, cols, a.x);
  const __mmask16 any = _mm512_cmp_ps_mask(y, none, _CMP_NEQ_UQ);
  const auto all_top = static_cast<__mmask16>(_mm512_cmp_ps_mask(y, _mm512_set1_ps(top), _CMP_GE_OQ) | ~in_row);
  return {rose, all_top == kAllLanes16 ? RowKind::full : any != 0 ? RowKind::mixed : RowKind::none};
}
#endif

// Method: reach_row's phases on a row held in registers (see load_regs),
// the same candidates in the same order as reach_row's memory path, so the
// same bits.
template <int N>
ReachRow reach_row_regs(float* v, const ReachSources& in, int cols, float add_s, float floor_s, float top) {
  RegRow<v8f, N> a;
  row_begin(a, v, cols, add_s);
  row_stencil(a, in, cols);
  row_lateral(a, cols, &in.lateral_s);
  return row_end<true>(a, v, cols, floor_s, top);
}
// Method: reach_finish_row's cell rule on a row of one word held in
// registers (see load_regs): per vector the lane masks of `visible` and
// `valid`, the capped or dropped budgets, and the occluded bits packed by
// movemask; one load and one store of the row (lanes past cols hold
// kNoReach: never occluded, left out of the kind).
template <int N>
RowKind finish_regs(float* v, std::uint64_t valid, std::uint64_t visible, int cols, float mark_s,
                    std::uint64_t* occluded) {
  v8f x[N];
  load_regs(v, cols, x);
  const v8i last = kIotaI < last_count(cols, N);
  std::uint64_t occ = 0;
  v8i any = {}, all_top = ~v8i{};
#pragma GCC unroll 4
  for (int i = 0; i < N; ++i) {
    const v8f capped = 0.0f < x[i] ? v8f{} : x[i];  // std::min(x, 0.0f), bit for bit
    x[i] = lane_bits(&visible, kW * i) != 0 ? kNone : capped;
    const v8i o = (x[i] >= -mark_s) & (lane_bits(&valid, kW * i) != 0);
    occ |= static_cast<std::uint64_t>(pack_byte(o)) << (kW * i);
    any |= x[i] != kNoReach;
    all_top &= i < N - 1 ? x[i] >= 0.0f : (x[i] >= 0.0f) | ~last;
  }
  store_regs(v, cols, x);
  *occluded = occ;
  bool any_s = false, all_s = true;
  for (int k = 0; k < kW; ++k) any_s |= any[k] != 0, all_s &= all_top[k] != 0;
  return all_s ? RowKind::full : any_s ? RowKind::mixed : RowKind::none;
}
}  // namespace

bool reach_from_row(const float* __restrict src, float* __restrict dst, int cols, int offset, float cost0_s,
                    float cost1_s) {
  const int lo = std::max(0, -offset), hi = std::min(cols, cols - offset);
  return max_into(dst, src, offset, lo, hi, cost0_s, cost1_s) > 0.0f;
}

bool reach_along_row(float* __restrict v, int cols, float step_s, float* __restrict scratch) {
  float rise = 0.0f;
  for (int shift = 1; shift < cols; shift *= 2) {
    const float cost = step_s * static_cast<float>(shift);
    std::copy(v, v + cols, scratch);
    rise = std::max(rise, max_into(v, scratch, -shift, shift, cols, cost, 0.0f));     // from the left
    rise = std::max(rise, max_into(v, scratch, shift, 0, cols - shift, cost, 0.0f));  // from the right
  }
  return rise > 0.0f;
}

bool reach_pairs(const float* src, float* dst, const std::int32_t* from, const std::int32_t* to, const float* cost_s,
                 std::size_t n) {
  bool rose = false;
  for (std::size_t k = 0; k < n; ++k) {
    const float cand = src[from[k]] - cost_s[k];
    if (cand > dst[to[k]]) {
      dst[to[k]] = cand;
      rose = true;
    }
  }
  return rose;
}

RowKind reach_floor(float* v, int cols, float floor_s, float top) {
  v8f hi = kNoReach + v8f{}, lo = std::numeric_limits<float>::infinity() + v8f{};
  int c = 0;
  for (; c + kW <= cols; c += kW) {
    v8f x = load(v + c);
    x = x < floor_s ? kNoReach + v8f{} : x;
    store(v + c, x);
    hi = vmax(hi, x);
    lo = x < lo ? x : lo;
  }
  float h = hmax(hi), l = hmin(lo);
  for (; c < cols; ++c) {
    if (v[c] < floor_s) v[c] = kNoReach;
    h = std::max(h, v[c]);
    l = std::min(l, v[c]);
  }
  return l >= top ? RowKind::full : h != kNoReach ? RowKind::mixed : RowKind::none;
}

RowKind reach_floor_fused(float* v, int cols, float floor_s, float top) {
  if (cols < kW) return reach_floor(v, cols, floor_s, top);
  v8f hi = kNoReach + v8f{}, lo = std::numeric_limits<float>::infinity() + v8f{};
  int c = 0;
  for (; c + kW <= cols; c += kW) floor_vector(v, c, floor_s, hi, lo);
  if (c < cols) floor_vector(v, cols - kW, floor_s, hi, lo);
  const float h = hmax(hi), l = hmin(lo);
  return l >= top ? RowKind::full : h != kNoReach ? RowKind::mixed : RowKind::none;
}

// Method: the chamfer sweep of reach_from_row (per stencil row) and the
// lateral doubling of reach_along_row, in one call per row: rows that fit
// the registers take reach_row_regs, the others the memory path below,
// without a branch per column (see take). Phases: (1) add, (2) stencil rows, (3)
// lateral doubling, (4) floor and kind, then the rise against phase 1.
ReachRow reach_row(float* __restrict v, const ReachSources& in, int cols, float add_s, float floor_s, float top,
                   float* __restrict scratch) {
  if (fits_registers(in, cols)) switch ((cols + kW - 1) / kW) {
      case 1: return reach_row_regs<1>(v, in, cols, add_s, floor_s, top);
      case 2: return reach_row_regs<2>(v, in, cols, add_s, floor_s, top);
      case 3: return reach_row_regs<3>(v, in, cols, add_s, floor_s, top);
      default: return reach_row_regs<4>(v, in, cols, add_s, floor_s, top);
    }
  float *was = scratch, *copy = scratch + cols;
  if (add_s > 0)  // (1); adding 0 would turn -0 into +0
    for (int c = 0; c < cols; ++c) v[c] += add_s;
  copy_row(v, was, cols);
  for (int s = 0; s < in.count; ++s) {  // (2)
    if (in.row[s] == nullptr) continue;
    const int offset = in.offset[s];
    take(v, in.row[s], offset, std::max(0, -offset), std::min(cols, cols - offset), in.cost[2 * s], in.cost[2 * s + 1]);
  }
  for (int shift = 1; shift < cols; shift *= 2) {  // (3)
    const float cost = in.lateral_s * static_cast<float>(shift);
    copy_row(v, copy, cols);
    take(v, copy, -shift, shift, cols, cost, 0.0f);
    take(v, copy, shift, 0, cols - shift, cost, 0.0f);
  }
  const bool rose = any_above(v, was, cols);
  return {rose, reach_floor_fused(v, cols, floor_s, top)};  // (4)
}

namespace {
// v[c] = value for c in [0, cols), by whole vectors, the last ending at cols
// (a fill is idempotent, so the last may overlap the one before it).
inline void fill_row(float* v, int cols, float value) {
  if (cols < kW) {
    for (int c = 0; c < cols; ++c) v[c] = value;
    return;
  }
  const v8f x = value + v8f{};
  for (int c = 0; c + kW <= cols; c += kW) store(v + c, x);
  store(v + cols - kW, x);
}
// Sanitizer builds: a skipped row must hold `value` (reach_sweep's
// preconditions); a violation traps.
inline void check_skipped([[maybe_unused]] const float* row, [[maybe_unused]] int cols, [[maybe_unused]] float value) {
#if defined(UMBRA_CHECK_PRECONDITIONS)
  for (int c = 0; c < cols; ++c)
    if (!(row[c] == value)) __builtin_trap();
#endif
}
inline int row_at(const ReachSweep& s, int n) { return s.dir > 0 ? n : s.rows - 1 - n; }
// A whole sweep at the n-th row, the first of a run of empty rows whose
// stencil rows are empty too (so each row of it is quiet): past the run.
int past_empty_rows(const ReachSweep& s, int n) {
  constexpr auto kEmpty = static_cast<std::uint8_t>(RowKind::none);
  int m = n;
  for (; m < s.visit && s.kind[row_at(s, m)] == kEmpty; ++m)
    check_skipped(s.lane + static_cast<std::size_t>(row_at(s, m)) * s.cols, s.cols, kNoReach);
  return m;
}

// reach_sweep's control, shared by both row paths, a row at a time (so
// that two sweeps can be interleaved): which rows are quiet (filled or
// skipped), where a sweep from the entry stops, and the rises. Runs of
// empty rows are passed over in a tight loop (most of a map's rows hold
// nothing). Path: process(row, r) -> ReachRow for a row to redo;
// skip_empty() after a run of empty rows, skip_full() after a full one.
template <class Path>
struct SweepCursor {
  const ReachSweep& s;
  Path& path;
  int n = 0;          // rows visited
  bool rose1, rose2;  // whether the row one / two before rose
  SweepCursor(const ReachSweep& sweep, Path& p) : s(sweep), path(p), rose1(sweep.from_entry), rose2(false) {}
  // The next row, or run of empty rows; false once the sweep has ended.
  [[gnu::always_inline]] bool step() {
    constexpr auto kEmpty = static_cast<std::uint8_t>(RowKind::none), kFull = static_cast<std::uint8_t>(RowKind::full);
    if (n >= s.visit) return false;
    const int r = row_at(s, n);
    float* row = s.lane + static_cast<std::size_t>(r) * s.cols;
    const std::uint8_t kind = s.kind[r];
    if (!s.from_entry && kind == kEmpty && (n < 1 || s.kind[r - s.dir] == kEmpty) &&
        (n < 2 || s.kind[r - 2 * s.dir] == kEmpty)) {
      n = past_empty_rows(s, n);
      path.skip_empty();
      return true;
    }
    if (kind == kFull || (s.from_entry && n > 0 && !rose1 && !rose2)) {  // quiet
      if (kind != kFull) return false;  // a sweep from the entry ends at its first quiet row past the entry
      if (s.add_s > 0 || s.stale) fill_row(row, s.cols, s.top_s);
      check_skipped(row, s.cols, s.top_s);
      path.skip_full();
      rose2 = rose1;
      rose1 = false;
      ++n;
      return true;
    }
    const ReachRow out = path.process(row, r);
    s.kind[r] = static_cast<std::uint8_t>(out.kind);
    rose2 = rose1;
    rose1 = out.rose || n == 0;
    ++n;
    return true;
  }
};
template <class Path>
void sweep_rows(const ReachSweep& s, Path& path) {
  SweepCursor<Path> cursor(s, path);
  while (cursor.step()) {}
}
// Rows of any width: reach_row per row, its sources from memory.
struct MemoryPath {
  const ReachSweep& s;
  float* scratch;
  void skip_empty() {}
  void skip_full() {}
  ReachRow process(float* row, int r) {
    static constexpr int kOffsets[kChamferSteps] = {-2, -1, 0, 1, 2, -1, 1};
    const float* src[kChamferSteps];
    for (int k = 0; k < kChamferSteps; ++k) {
      const int sr = r - kChamferStencil[k][0] * s.dir;
      src[k] = sr < 0 || sr >= s.rows ? nullptr : s.lane + static_cast<std::size_t>(sr) * s.cols;
    }
    const float* cost = s.cost + r * s.cost_stride;
    const ReachSources in{src, kOffsets, cost, kChamferSteps, cost[2 * kChamferSteps]};
    return reach_row(row, in, s.cols, s.add_s, s.floor_s, s.top_s, scratch);
  }
};
// Rows of N vectors: the row before and the one before it stay in registers
// (kNone before the first rows: no candidate, as a missing source), so a
// row's chain starts from the previous row's result, not from its store.
// In a whole sweep the next row takes a row before its floor, which keeps
// the floor off the chain and stores the same bits: a budget under the
// floor gives candidates under it (no step has a negative cost), and those
// decide a cell only where it ends under the floor too, which the floor
// then drops. (Only the rises could differ; a whole sweep does not use them.)
template <class V, int N>
struct RegisterPath {
  const ReachSweep& s;
  V near[N], far[N];
  explicit RegisterPath(const ReachSweep& sweep) : s(sweep) {
    for (int i = 0; i < N; ++i) near[i] = far[i] = Simd<V>::none;
  }
  void shift(const V (&x)[N]) {
    for (int i = 0; i < N; ++i) far[i] = near[i], near[i] = x[i];
  }
  // Skipped rows are not read back (reach_sweep's preconditions): a load
  // right after a fill's overlapping stores would miss store-to-load
  // forwarding. After empty rows both stencil rows are empty (a row before
  // them that was redone holds only budgets under the floor, if any: the
  // same floored results, see above).
  void skip_empty() {
    for (int i = 0; i < N; ++i) near[i] = far[i] = Simd<V>::none;
  }
  void skip_full() {
    V x[N];
    for (int i = 0; i < N - 1; ++i) x[i] = s.top_s + V{};
    x[N - 1] = Simd<V>::iota_i < last_count<V>(s.cols, N) ? s.top_s + V{} : Simd<V>::none;
    shift(x);
  }
  [[gnu::always_inline]] ReachRow process(float* row, int r) {  // (a call would keep near and far in memory)
    RegRow<V, N> a;
    row_begin(a, row, s.cols, s.add_s);
    const float* cost = s.cost + r * s.cost_stride;
    chamfer_regs(a.x, near, far, cost);
    a.x[N - 1] = a.last ? a.x[N - 1] : Simd<V>::none;
    row_lateral(a, s.cols, cost + 2 * kChamferSteps);
    if (s.from_entry) {  // the rises decide where the sweep stops: the next row takes the floored row
      const ReachRow out = row_end<true>(a, row, s.cols, s.floor_s, s.top_s);
      shift(a.x);
      return out;
    }
    V pass[N];  // whole sweep: the next row takes the row before its floor (see above)
    for (int i = 0; i < N; ++i) pass[i] = a.x[i];
    const ReachRow out = row_end<false>(a, row, s.cols, s.floor_s, s.top_s);
    shift(pass);
    return out;
  }
};
template <class V, int N>
void sweep_registers(const ReachSweep& sweep) {
  // A copy that no store can reach: the stores through kind (bytes, which
  // may alias anything) would otherwise reload every field per row.
  const ReachSweep s = sweep;
  RegisterPath<V, N> path(s);
  sweep_rows(s, path);
}
}  // namespace

// Method: the sweep control (sweep_rows) over one of two row paths: rows of
// kW to kW * kMaxRegs columns in registers (RegisterPath), others by
// reach_row from memory (MemoryPath).
void reach_sweep(const ReachSweep& s, float* __restrict scratch) {
#if defined(__AVX512F__)
  if (s.cols > kW && s.cols <= 2 * kW) return sweep_registers<v16f, 1>(s);
#endif
  if (s.cols >= kW && s.cols <= kW * kMaxRegs) switch ((s.cols + kW - 1) / kW) {
      case 1: return sweep_registers<v8f, 1>(s);
      case 2: return sweep_registers<v8f, 2>(s);
      case 3: return sweep_registers<v8f, 3>(s);
      default: return sweep_registers<v8f, 4>(s);
    }
  MemoryPath path{s, scratch};
  sweep_rows(s, path);
}

bool reach_pair_interleaves(int cols) {
#if defined(__AVX512F__)
  return cols > kW && cols <= 2 * kW;
#else
  static_cast<void>(cols);
  return false;
#endif
}

// Method: where both lanes take the 16-float register path, their sweeps
// stepped a row each in turn (SweepCursor): each row waits for the row
// before it through its chain, and the other lane's row fills that wait.
// Else one after the other. Either way each lane's bits are reach_sweep's.
void reach_sweep_pair(const ReachSweep& a, const ReachSweep& b, float* __restrict scratch_a,
                      float* __restrict scratch_b) {
#if defined(__AVX512F__)
  if (reach_pair_interleaves(a.cols) && reach_pair_interleaves(b.cols)) {
    const ReachSweep sa = a, sb = b;  // copies, as in sweep_registers
    RegisterPath<v16f, 1> pa(sa), pb(sb);
    SweepCursor<RegisterPath<v16f, 1>> ca(sa, pa), cb(sb, pb);
    bool more_a = true, more_b = true;
    while (more_a && more_b) more_a = ca.step(), more_b = cb.step();
    while (more_a) more_a = ca.step();
    while (more_b) more_b = cb.step();
    return;
  }
#endif
  reach_sweep(a, scratch_a);
  reach_sweep(b, scratch_b);
}

void reach_fill_row(float* v, int cols, float value) { fill_row(v, cols, value); }

// Method: rows of kW to kW * kMaxRegs columns in registers (finish_regs);
// others per 8 columns the bits of `visible` and `valid` as lane masks (8
// bits of one word, since c is a multiple of 8), the cell rule of the scalar
// tail as vector selects, and the occluded bits packed back into a byte.
RowKind reach_finish_row(float* v, const std::uint64_t* valid, const std::uint64_t* visible, int cols, float mark_s,
                         std::uint64_t* occluded) {
  if (cols >= kW && cols <= kW * kMaxRegs) switch ((cols + kW - 1) / kW) {
      case 1: return finish_regs<1>(v, *valid, *visible, cols, mark_s, occluded);
      case 2: return finish_regs<2>(v, *valid, *visible, cols, mark_s, occluded);
      case 3: return finish_regs<3>(v, *valid, *visible, cols, mark_s, occluded);
      default: return finish_regs<4>(v, *valid, *visible, cols, mark_s, occluded);
    }
  const int words = (cols + 63) / 64;
  std::fill(occluded, occluded + words, 0);
  v8i any = {}, all_top = ~v8i{};
  int c = 0;
  for (; c + kW <= cols; c += kW) {
    const v8f x = load(v + c);
    const v8f capped = 0.0f < x ? v8f{} : x;  // std::min(x, 0.0f), bit for bit
    const v8f n = lane_bits(visible, c) != 0 ? kNoReach + v8f{} : capped;
    store(v + c, n);
    const v8i occ = (n >= -mark_s) & (lane_bits(valid, c) != 0);
    occluded[c / 64] |= static_cast<std::uint64_t>(pack_byte(occ)) << (c % 64);
    any |= n != kNoReach;
    all_top &= n >= 0.0f;
  }
  bool any_s = false, all_s = true;
  for (int k = 0; k < kW; ++k) any_s |= any[k] != 0, all_s &= all_top[k] != 0;
  for (; c < cols; ++c) {  // tail
    v[c] = bit(visible, c) ? kNoReach : std::min(v[c], 0.0f);
    if (v[c] >= -mark_s && bit(valid, c)) occluded[c / 64] |= std::uint64_t{1} << (c % 64);
    any_s |= v[c] != kNoReach;
    all_s &= v[c] >= 0.0f;
  }
  return all_s ? RowKind::full : any_s ? RowKind::mixed : RowKind::none;
}

}  // namespace umbra::kernels
