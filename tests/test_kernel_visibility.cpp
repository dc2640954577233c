// Visibility kernels (kernels/include/umbra/kernels/visibility.hpp) against
// exact ray casting in double: random scenes of a sensor, occluder segments
// (loose ones and rectangles) and circles; random cell centres and targets.
// Fixed seeds: deterministic.
//
// The kernels' guarantee, from visibility.hpp, kernels/src/visibility.cpp and
// docs/design.md ("Depth per bin is the minimum over the bin: conservative
// near shadow edges (a sliver at most one bin wide is counted occluded)"; "a
// bin spans at most 8/B radians"; bin_in_fov: "a bin partly inside the field
// of view counts"), stated as what the tests check:
//
//  D (depth buffer). depth2[b] is min(range, nearest occluder part whose
//    bearing lies in bin b)^2. Checked per bin against the exact minimum over
//    the bin's wedge (bin edges from the diamond angle, in double) shrunk and
//    expanded by kAng: never deeper than the nearest part in the shrunk wedge
//    (the conservative side), never shallower than the nearest part in the
//    expanded wedge, both within kRel x the occluder's extent (its farthest
//    point from the sensor: float coordinates relative to the sensor carry
//    errors of that size, which dominate for an occluder passing millimetres
//    from the sensor).
//  C1 (cells, conservative). A cell the kernel calls visible is visible by
//    exact ray casting (inside range and field of view, and the segment from
//    the sensor to it crosses no occluder segment and no circle), except
//    within float tolerance of a boundary: kRel (relative) of the range, of an
//    occluder (distance from the cell to a segment or circle, relative to the
//    larger of the cell's distance and the occluder's extent), or kAng radians
//    of the field-of-view edge or of an occluder's shadow edge (the bearing of
//    a segment end or circle tangent).
//  C2 (cells, not over-occluding). A cell whose whole wedge of half-angle
//    8/B + kAng around its bearing is free of occluders up to its distance
//    (with the kRel allowances above), inside the range and the field of view
//    by the same margins, is reported visible. Being more than a bin from
//    every shadow edge is not enough: the bin's depth is its minimum, so the
//    cells just in front of an occluder that crosses the bin obliquely are
//    lost too (about a fifth of the lost cells here), still within one bin.
//
// Oracle numerics: GCC defaults C++ to -ffp-contract=fast (FMA), so exactly
// equal bearings can differ by 1e-17; critical bearings closer than 1e-12
// rad are merged (critical_bearings). See fl() for a GCC 12 miscompile that
// the reference avoids.
//  T1, T2 (targets, segment_visible / circle_visible): some part of the
//    target is visible by exact ray casting (the target does not hide itself)
//    when the kernel says visible, except within the tolerances above and
//    the documented slack (a target part in a bin partly inside the field of
//    view, i.e. at most one bin, 8/B rad, outside it; the self-slack of 1e-5
//    on the squared depth); and a target with a point whose wedge of
//    half-angle 8/B + kAng is clear (as in C2), inside the field of view by
//    8/B + kAng, is reported visible.
//
// kRel and kAng are float rounding allowances (float epsilon is 6e-8; a
// diamond angle near 4 has an ulp of 4.8e-7), not approximation allowances:
// the tests report how much of them the kernel actually needs.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "umbra/kernels/visibility.hpp"

namespace umbra {
namespace {

using kernels::PolarView;

constexpr double kRel = 1e-5;  // relative distance allowance for float rounding
constexpr double kAng = 1e-5;  // angular allowance (radians) for float rounding
constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct V2 {
  double x = 0, y = 0;
};
V2 operator+(V2 a, V2 b) { return {a.x + b.x, a.y + b.y}; }
V2 operator-(V2 a, V2 b) { return {a.x - b.x, a.y - b.y}; }
V2 operator*(double s, V2 a) { return {s * a.x, s * a.y}; }
double dot(V2 a, V2 b) { return a.x * b.x + a.y * b.y; }
double cross(V2 a, V2 b) { return a.x * b.y - a.y * b.x; }
double norm(V2 a) { return std::hypot(a.x, a.y); }
V2 unit(V2 a) { return (1.0 / norm(a)) * a; }
V2 rot(V2 u, double a) { return {u.x * std::cos(a) - u.y * std::sin(a), u.x * std::sin(a) + u.y * std::cos(a)}; }
double angle_from(V2 u, V2 v) { return std::atan2(cross(u, v), dot(u, v)); }  // signed, (-pi, pi]

// Outlines and targets, in coordinates relative to the sensor (doubles of the
// floats the kernel gets, so both see the same geometry).
struct Seg {
  float ax, ay, bx, by;  // world, as passed to the kernel
  V2 a, b;               // relative to the sensor
  double scale = 0;      // farthest point from the sensor: float errors of its distances scale with it
};
struct Circ {
  float cx, cy, r;
  V2 c;
  double rad;
  double scale = 0;
};

struct Scene {
  PolarView v;
  double range = 0, cos_half = -2, half = kPi;  // half: half field of view (rad)
  bool full = true;                             // 360 degrees
  V2 h;                                         // unit heading (double)
  double bin_rad = 0;                           // 8 / B: the widest a bin can be
  std::vector<Seg> segs;                        // occluder segments (id = index)
  std::vector<Circ> circs;                      // occluder circles (id = 1000 + index)
  std::vector<Seg> extra_segs;                  // targets that do not occlude
  std::vector<Circ> extra_circs;
  std::vector<V2> edges;  // unit bearings of shadow edges (segment ends, tangents)
  std::vector<float> depth;
  std::vector<std::int32_t> owner;
};

// Every float the kernel gets comes from here. Not inlined: GCC 12.2 at -O2
// -march=native (SLP vectoriser) miscompiles "store static_cast<float>(d),
// read it back as double" into reusing d unrounded, which would make the
// reference see other coordinates than the kernel. A call boundary keeps the
// rounding.
[[gnu::noinline]] float fl(double x) { return static_cast<float>(x); }

Seg make_seg(const Scene& s, V2 a, V2 b) {
  Seg g{fl(s.v.sx + a.x), fl(s.v.sy + a.y), fl(s.v.sx + b.x), fl(s.v.sy + b.y), {}, {}};
  g.a = {static_cast<double>(g.ax) - s.v.sx, static_cast<double>(g.ay) - s.v.sy};
  g.b = {static_cast<double>(g.bx) - s.v.sx, static_cast<double>(g.by) - s.v.sy};
  g.scale = std::max(norm(g.a), norm(g.b));
  return g;
}
Circ make_circ(const Scene& s, V2 c, double r) {
  Circ k{fl(s.v.sx + c.x), fl(s.v.sy + c.y), fl(r), {}, 0};
  k.c = {static_cast<double>(k.cx) - s.v.sx, static_cast<double>(k.cy) - s.v.sy};
  k.rad = k.r;
  k.scale = norm(k.c) + k.rad;
  return k;
}

double log_uniform(std::mt19937& rng, double lo, double hi) {
  return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(rng));
}
V2 polar(double r, double a) { return {r * std::cos(a), r * std::sin(a)}; }
// A random point at distance lo..hi x range, any bearing. (Each draw is its
// own statement: the order of evaluation of arguments is unspecified, and the
// scenes must not depend on the compiler.)
V2 random_place(std::mt19937& rng, double range, double lo, double hi) {
  const double r = range * std::uniform_real_distribution<double>(lo, hi)(rng);
  const double a = std::uniform_real_distribution<double>(-kPi, kPi)(rng);
  return polar(r, a);
}

Scene make_scene(std::mt19937& rng, int idx) {
  std::uniform_real_distribution<double> u01(0.0, 1.0), ang(-kPi, kPi);
  Scene s;
  // World coordinates up to 2 km (the engine's local frame): the kernel works
  // on float differences.
  s.v.sx = fl(-2000 + 4000 * u01(rng));
  s.v.sy = fl(-2000 + 4000 * u01(rng));
  s.v.range_m = fl(5 + 75 * u01(rng));
  s.range = s.v.range_m;
  // Coarse (64 bins) to fine (cells of 5 cm at 80 m: ~26000 bins).
  s.v.bins = idx % 4 == 0 ? 64 : kernels::bins_for(s.v.range_m, fl(log_uniform(rng, 0.05, 2.0)));
  s.bin_rad = 8.0 / s.v.bins;
  const double heading = ang(rng);
  s.v.hx = fl(std::cos(heading));
  s.v.hy = fl(std::sin(heading));
  s.h = unit({s.v.hx, s.v.hy});
  if (idx % 2 == 0) {
    s.v.cos_half_fov = -2;
  } else {
    // Fields of view from 10 to 350 degrees; cos(bearing - heading) >= the
    // stored float is the contract (PolarView), so the reference uses it too.
    s.v.cos_half_fov = fl(std::cos(0.5 * (10 + 340 * u01(rng)) * kPi / 180));
    s.full = false;
    s.cos_half = s.v.cos_half_fov;
    s.half = std::acos(s.cos_half);
  }
  const double R = s.range;
  const int nseg = std::uniform_int_distribution<int>(0, 6)(rng);
  for (int i = 0; i < nseg; ++i) {
    const V2 c = random_place(rng, R, 0.05, 1.1);
    const double half_length = 0.5 * log_uniform(rng, 0.05, 25.0);
    const V2 d = polar(half_length, ang(rng));
    s.segs.push_back(make_seg(s, c - d, c + d));
  }
  const int nrect = std::uniform_int_distribution<int>(0, 2)(rng);
  for (int i = 0; i < nrect; ++i) {  // a vehicle: its 4 edges
    const V2 c = random_place(rng, R, 0.05, 1.0);
    const double th = ang(rng);
    const double hl = 0.3 + 2.7 * u01(rng);
    const double hw = 0.3 + 1.2 * u01(rng);
    const V2 ex = polar(hl, th), ey = polar(hw, th + kPi / 2);
    const V2 q[4] = {c + ex + ey, c - ex + ey, c - ex - ey, c + ex - ey};
    for (int k = 0; k < 4; ++k) s.segs.push_back(make_seg(s, q[k], q[(k + 1) % 4]));
  }
  const int ncirc = std::uniform_int_distribution<int>(0, 3)(rng);
  for (int i = 0; i < ncirc; ++i) {
    const V2 c = random_place(rng, R, 0.05, 1.1);
    s.circs.push_back(make_circ(s, c, log_uniform(rng, 0.05, 4.0)));
  }
  if (idx % 25 == 7) {  // a circle around the sensor
    const V2 c = random_place(rng, 0.5, 0.0, 1.0);
    s.circs.push_back(make_circ(s, c, 0.6 + u01(rng)));
  }
  for (int i = 0; i < 3; ++i) {
    const V2 c = random_place(rng, R, 0.05, 1.1);
    const double half_length = 0.5 * log_uniform(rng, 0.1, 10.0);
    const V2 d = polar(half_length, ang(rng));
    s.extra_segs.push_back(make_seg(s, c - d, c + d));
  }
  {
    const V2 c = random_place(rng, R, 0.05, 1.1);
    s.extra_circs.push_back(make_circ(s, c, log_uniform(rng, 0.1, 2.0)));
  }
  for (const Seg& g : s.segs) {
    s.edges.push_back(unit(g.a));
    s.edges.push_back(unit(g.b));
  }
  for (const Circ& k : s.circs) {
    const double D = norm(k.c);
    if (D <= k.rad) continue;
    const double t = std::asin(k.rad / D);
    s.edges.push_back(rot(unit(k.c), -t));
    s.edges.push_back(rot(unit(k.c), t));
  }
  s.depth.assign(static_cast<std::size_t>(s.v.bins), -1.0f);
  s.owner.assign(static_cast<std::size_t>(s.v.bins), -1);
  kernels::depth_clear(s.depth, s.v);
  for (std::size_t i = 0; i < s.segs.size(); ++i) {
    const Seg& g = s.segs[i];
    kernels::depth_add_segment(s.depth, s.owner, s.v, g.ax, g.ay, g.bx, g.by, static_cast<std::int32_t>(i));
  }
  for (std::size_t i = 0; i < s.circs.size(); ++i) {
    const Circ& k = s.circs[i];
    kernels::depth_add_circle(s.depth, s.owner, s.v, k.cx, k.cy, k.r, static_cast<std::int32_t>(1000 + i));
  }
  return s;
}

// ---------------------------------------------------------------------------
// Exact geometry (double, sensor at the origin).
// ---------------------------------------------------------------------------

// Whether the sight segment [0, p] crosses segment [a, b] (proper crossing;
// touching is a measure-zero event for random data).
bool seg_blocks(const Seg& g, V2 p) {
  const double d1 = cross(p, g.a), d2 = cross(p, g.b);
  if (!(d1 * d2 < 0)) return false;
  const V2 e = g.b - g.a;
  const double d3 = cross(e, V2{} - g.a), d4 = cross(e, p - g.a);
  return d3 * d4 < 0;
}
// Whether [0, p] meets the closed disc (the sensor inside it: everything).
bool circ_blocks(const Circ& k, V2 p) {
  if (dot(k.c, k.c) <= k.rad * k.rad) return true;
  const double t = std::clamp(dot(k.c, p) / dot(p, p), 0.0, 1.0);
  const V2 q = k.c - t * p;
  return dot(q, q) <= k.rad * k.rad;
}
bool in_fov(const Scene& s, V2 p, double slack = 0) {
  return s.full || std::fabs(angle_from(s.h, p)) <= s.half + slack;
}
// Exact visibility of a point; skip_seg / skip_circ: a target that does not
// hide itself.
bool exact_visible(const Scene& s, V2 p, int skip_seg = -1, int skip_circ = -1) {
  if (!(norm(p) < s.range) || !in_fov(s, p)) return false;
  for (std::size_t i = 0; i < s.segs.size(); ++i)
    if (static_cast<int>(i) != skip_seg && seg_blocks(s.segs[i], p)) return false;
  for (std::size_t i = 0; i < s.circs.size(); ++i)
    if (static_cast<int>(i) != skip_circ && circ_blocks(s.circs[i], p)) return false;
  return true;
}

double dist_to_seg(const Seg& g, V2 p) {
  const V2 e = g.b - g.a;
  const double t = std::clamp(dot(p - g.a, e) / dot(e, e), 0.0, 1.0);
  return norm(p - (g.a + t * e));
}

// Nearest distance from the sensor of the part of a segment / disc inside the
// wedge from direction lo counter-clockwise to hi (opening below pi); kInf
// when nothing of it is inside.
double wedge_min(V2 lo, V2 hi, const Seg& g) {
  const V2 e = g.b - g.a;
  double t0 = 0, t1 = 1;
  // cross(lo, a + t e) >= 0 and cross(a + t e, hi) >= 0.
  const double c[2][2] = {{cross(lo, g.a), cross(lo, e)}, {cross(g.a, hi), cross(e, hi)}};
  for (const auto& k : c) {
    if (k[1] == 0) {
      if (k[0] < 0) return kInf;
    } else if (k[1] > 0) {
      t0 = std::max(t0, -k[0] / k[1]);
    } else {
      t1 = std::min(t1, -k[0] / k[1]);
    }
  }
  if (t0 > t1) return kInf;
  const double t = std::clamp(-dot(g.a, e) / dot(e, e), t0, t1);
  return norm(g.a + t * e);
}
double wedge_min(V2 lo, V2 hi, const Circ& k) {
  const double D = norm(k.c);
  if (D <= k.rad) return 0;
  if (cross(lo, k.c) >= 0 && cross(k.c, hi) >= 0) return D - k.rad;
  const V2 e = dot(lo, k.c) > dot(hi, k.c) ? lo : hi;  // the edge nearer the centre
  const double along = dot(e, k.c), off = cross(e, k.c);
  if (along <= 0 || off * off >= k.rad * k.rad) return kInf;
  return along - std::sqrt(k.rad * k.rad - off * off);
}
// Nearest occluder inside the wedge of half-angle w around direction u, less
// its float allowance (skipping a target that does not hide itself).
double wedge_clearance(const Scene& s, V2 u, double w, int skip_seg = -1, int skip_circ = -1) {
  const V2 lo = rot(u, -w), hi = rot(u, w);
  double m = kInf;
  for (std::size_t i = 0; i < s.segs.size(); ++i)
    if (static_cast<int>(i) != skip_seg) m = std::min(m, wedge_min(lo, hi, s.segs[i]) - kRel * s.segs[i].scale);
  for (std::size_t i = 0; i < s.circs.size(); ++i)
    if (static_cast<int>(i) != skip_circ) m = std::min(m, wedge_min(lo, hi, s.circs[i]) - kRel * s.circs[i].scale);
  return m;
}

// Unit-diamond direction of diamond angle p, in double (the kernel's
// diamond_dir), normalised.
V2 diamond_dir(double p) {
  p = std::fmod(p, 4.0);
  if (p < 2) return unit({1 - p, 1 - std::fabs(1 - p)});
  return unit({p - 3, -(1 - std::fabs(p - 3))});
}
double diamond_angle(V2 d) {
  const double sum = std::fabs(d.x) + std::fabs(d.y), u = d.x / sum;
  return d.y >= 0 ? 1 - u : 3 + u;
}

// ---------------------------------------------------------------------------
// D: the depth buffer, bin by bin.
// ---------------------------------------------------------------------------
struct DepthStats {
  long bins = 0, touched = 0, untouched = 0;
  double worst_deeper = 0, worst_shallower = 0;  // relative, beyond the shrunk / expanded wedge
};

void check_depth(const Scene& s, DepthStats& st) {
  const int B = s.v.bins;
  const float range2 = s.v.range_m * s.v.range_m;  // what depth_clear stores (the float product)
  // Bins each occluder may reach (its exact span plus one bin each way);
  // every other bin must still hold range^2 exactly.
  std::vector<std::vector<int>> near(static_cast<std::size_t>(B));
  const auto mark = [&](double p0, double p1, int id) {  // p1 >= p0, may exceed 4
    const int b0 = static_cast<int>(std::floor(p0 * B / 4)) - 1, b1 = static_cast<int>(std::floor(p1 * B / 4)) + 1;
    for (int b = b0; b <= std::min(b1, b0 + B - 1); ++b)
      near[static_cast<std::size_t>(((b % B) + B) % B)].push_back(id);
  };
  for (std::size_t i = 0; i < s.segs.size(); ++i) {
    V2 a = s.segs[i].a, b = s.segs[i].b;
    if (cross(a, b) < 0) std::swap(a, b);
    double p0 = diamond_angle(a), p1 = diamond_angle(b);
    if (p1 < p0) p1 += 4;
    mark(p0, p1, static_cast<int>(i));
  }
  for (std::size_t i = 0; i < s.circs.size(); ++i) {
    const Circ& k = s.circs[i];
    const double D = norm(k.c);
    if (D <= k.rad) {
      mark(0, 4, 1000 + static_cast<int>(i));
      continue;
    }
    const double t = std::asin(k.rad / D);
    double p0 = diamond_angle(rot(k.c, -t)), p1 = diamond_angle(rot(k.c, t));
    if (p1 < p0) p1 += 4;
    mark(p0, p1, 1000 + static_cast<int>(i));
  }
  const auto occ_min = [&](int id, V2 lo, V2 hi) {
    return id >= 1000 ? wedge_min(lo, hi, s.circs[static_cast<std::size_t>(id - 1000)])
                      : wedge_min(lo, hi, s.segs[static_cast<std::size_t>(id)]);
  };
  const auto allowance = [&](int id) {  // float error of the occluder's distances
    return kRel * (id >= 1000 ? s.circs[static_cast<std::size_t>(id - 1000)].scale
                              : s.segs[static_cast<std::size_t>(id)].scale);
  };
  for (int b = 0; b < B; ++b) {
    ++st.bins;
    const float got2 = s.depth[static_cast<std::size_t>(b)];
    if (near[static_cast<std::size_t>(b)].empty()) {
      ++st.untouched;
      ASSERT_EQ(got2, s.v.range_m * s.v.range_m) << "bin " << b << " of " << B << ": no occluder near it";
      ASSERT_EQ(s.owner[static_cast<std::size_t>(b)], -1) << "bin " << b;
      continue;
    }
    ++st.touched;
    const V2 lo = diamond_dir(4.0 * b / B), hi = diamond_dir(4.0 * (b + 1) / B);
    const V2 lo_in = rot(lo, kAng), hi_in = rot(hi, -kAng), lo_out = rot(lo, -kAng), hi_out = rot(hi, kAng);
    // inner, outer: the nearest part in the shrunk / expanded bin; the _hi /
    // _lo forms add / subtract each occluder's float allowance.
    double inner = s.range, outer = s.range, inner_hi = s.range * (1 + kRel), outer_lo = s.range * (1 - kRel);
    for (int id : near[static_cast<std::size_t>(b)]) {
      const double mi = occ_min(id, lo_in, hi_in), mo = occ_min(id, lo_out, hi_out);
      inner = std::min(inner, mi);
      outer = std::min(outer, mo);
      inner_hi = std::min(inner_hi, mi + allowance(id));
      outer_lo = std::min(outer_lo, mo - allowance(id));
    }
    const double got = std::sqrt(static_cast<double>(got2));
    ASSERT_LE(got2, range2) << "bin " << b;
    // Conservative side: not deeper than the nearest part well inside the bin.
    st.worst_deeper = std::max(st.worst_deeper, (got - inner) / ((inner_hi - inner) > 0 ? inner_hi - inner : 1));
    ASSERT_LE(got, inner_hi) << "bin " << b << " of " << B << " is deeper than its nearest occluder (" << inner << ")";
    // And not shallower than anything in the slightly widened bin.
    st.worst_shallower = std::max(st.worst_shallower, (outer - got) / ((outer - outer_lo) > 0 ? outer - outer_lo : 1));
    ASSERT_GE(got, outer_lo) << "bin " << b << " of " << B << " is shallower than every occluder in it (" << outer
                             << ")";
    // The owner is the occluder that set the depth (or none: still range^2).
    const std::int32_t own = s.owner[static_cast<std::size_t>(b)];
    if (got2 == s.v.range_m * s.v.range_m) {
      ASSERT_EQ(own, -1) << "bin " << b;
    } else {
      ASSERT_NE(own, -1) << "bin " << b;
      ASSERT_LE(occ_min(own, lo_out, hi_out), got + allowance(own)) << "bin " << b << " owner " << own;
    }
  }
}

TEST(KernelVisibility, DepthBufferIsTheNearestOccluderPerBin) {
  std::mt19937 rng(7001);
  DepthStats st;
  int scenes = 0;
  for (int idx = 0; idx < 300; ++idx) {
    const Scene s = make_scene(rng, idx);
    SCOPED_TRACE(testing::Message() << "scene " << idx << " bins " << s.v.bins);
    ASSERT_NO_FATAL_FAILURE(check_depth(s, st));
    ++scenes;
  }
  std::printf(
      "[ depth    ] %d scenes, %ld bins (%ld near occluders, %ld untouched); worst excess over the nearest "
      "occluder %.3f, worst shortfall %.3f (in units of the float allowance; <= 1 passes)\n",
      scenes, st.bins, st.touched, st.untouched, st.worst_deeper, st.worst_shallower);
}

// The depth is a minimum: the same for any order of the occluders
// (docs/design.md, "Order-independent").
TEST(KernelVisibility, DepthBufferDoesNotDependOnOccluderOrder) {
  std::mt19937 rng(7002);
  for (int idx = 0; idx < 200; ++idx) {
    const Scene s = make_scene(rng, idx);
    std::vector<float> d(s.depth.size());
    kernels::depth_clear(d, s.v);
    for (std::size_t i = s.circs.size(); i-- > 0;)
      kernels::depth_add_circle(d, {}, s.v, s.circs[i].cx, s.circs[i].cy, s.circs[i].r, 0);
    for (std::size_t i = s.segs.size(); i-- > 0;)
      kernels::depth_add_segment(d, {}, s.v, s.segs[i].ax, s.segs[i].ay, s.segs[i].bx, s.segs[i].by, 0);
    ASSERT_EQ(d, s.depth) << "scene " << idx;
  }
}

// ---------------------------------------------------------------------------
// C1, C2: visibility_cells (and point_visible) against ray casting.
// ---------------------------------------------------------------------------

// How close p is to the nearest boundary, in units of the allowances: <= 1
// means within float tolerance of range, field of view, an occluder or a
// shadow edge.
double boundary_closeness(const Scene& s, V2 p) {
  const double r = norm(p);
  double m = std::fabs(r - s.range) / (kRel * s.range);
  if (!s.full) m = std::min(m, std::fabs(std::fabs(angle_from(s.h, p)) - s.half) / kAng);
  for (const Seg& g : s.segs) m = std::min(m, dist_to_seg(g, p) / (kRel * std::max(r, g.scale)));
  for (const Circ& k : s.circs) m = std::min(m, std::fabs(norm(p - k.c) - k.rad) / (kRel * std::max(r, k.scale)));
  for (V2 e : s.edges) m = std::min(m, std::fabs(angle_from(e, p)) / kAng);
  return m;
}
bool near_shadow_edge(const Scene& s, V2 p, double w) {
  for (V2 e : s.edges)
    if (std::fabs(angle_from(e, p)) <= w) return true;
  return false;
}
// C2's premise.
bool clearly_visible(const Scene& s, V2 p) {
  const double r = norm(p);
  if (!(r < s.range * (1 - kRel)) || !in_fov(s, p, -kAng) || !exact_visible(s, p)) return false;
  return wedge_clearance(s, unit(p), s.bin_rad + kAng) > r * (1 + kRel);
}

// A random cell centre: half uniform over the disc of 1.15 x range, a quarter
// near a shadow edge (bearing offsets from 1e-8 rad to 4 bins), a quarter
// near an occluder (offsets from 1e-7 m to 0.5 m).
V2 random_cell(std::mt19937& rng, const Scene& s, int& kind) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double pick = u01(rng);
  const double sign = u01(rng) < 0.5 ? -1 : 1;
  if (pick < 0.25 && !s.edges.empty()) {
    kind = 1;
    const V2 e = s.edges[std::uniform_int_distribution<std::size_t>(0, s.edges.size() - 1)(rng)];
    const double dist = 1.15 * s.range * u01(rng);
    return dist * rot(e, sign * log_uniform(rng, 1e-8, 4 * s.bin_rad));
  }
  if (pick < 0.5 && !(s.segs.empty() && s.circs.empty())) {
    kind = 2;
    const std::size_t n = s.segs.size() + s.circs.size(), i = std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
    const double off = sign * log_uniform(rng, 1e-7, 0.5);
    if (i < s.segs.size()) {
      const Seg& g = s.segs[i];
      const V2 e = g.b - g.a, nrm = unit({-e.y, e.x});
      return g.a + u01(rng) * e + off * nrm;
    }
    const Circ& k = s.circs[i - s.segs.size()];
    return k.c + (k.rad + off) * polar(1.0, 2 * kPi * u01(rng));
  }
  kind = 0;
  const double dist = 1.15 * s.range * std::sqrt(u01(rng));
  return polar(dist, 2 * kPi * u01(rng));
}

struct CellStats {
  long cells = 0, uniform = 0;
  long exact_visible = 0, kernel_visible = 0;
  long false_visible = 0, false_visible_uniform = 0, false_visible_beyond_tolerance = 0;
  long false_hidden = 0, false_hidden_uniform = 0, false_hidden_near_edge = 0, clearly_visible_lost = 0;
  long clearly_visible = 0;
  double worst_closeness_of_false_visible = 0;  // largest boundary_closeness among false visibles (<= 1: tolerated)
};

void check_cells(const Scene& s, std::mt19937& rng, int rows, int cols, int words, CellStats& st) {
  const std::size_t n = static_cast<std::size_t>(rows) * cols;
  std::vector<float> cx(n), cy(n);
  std::vector<V2> rel(n);
  std::vector<int> kind(n);
  for (std::size_t i = 0; i < n; ++i) {
    const V2 p = random_cell(rng, s, kind[i]);
    cx[i] = fl(s.v.sx + p.x);
    cy[i] = fl(s.v.sy + p.y);
    rel[i] = {static_cast<double>(cx[i]) - s.v.sx, static_cast<double>(cy[i]) - s.v.sy};
  }
  const std::size_t nw = static_cast<std::size_t>(rows) * words;
  std::vector<std::uint64_t> vis(nw, 0xA5A5A5A5A5A5A5A5ull), inr(nw, 0x5A5A5A5A5A5A5A5Aull);
  kernels::visibility_cells(s.v, s.depth, cx.data(), cy.data(), rows, cols, words, vis.data(), inr.data());
  for (int r = 0; r < rows; ++r)
    for (int c = cols; c < 64 * words; ++c) {
      const std::size_t w = static_cast<std::size_t>(r) * words + c / 64;
      ASSERT_EQ((vis[w] >> (c % 64)) & 1u, 0u) << "visible bit past cols: row " << r << " col " << c;
      ASSERT_EQ((inr[w] >> (c % 64)) & 1u, 0u) << "in-range bit past cols: row " << r << " col " << c;
    }
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * cols + c, w = static_cast<std::size_t>(r) * words + c / 64;
      const bool kv = (vis[w] >> (c % 64)) & 1u, ki = (inr[w] >> (c % 64)) & 1u;
      const V2 p = rel[i];
      const double dist = norm(p);
      // point_visible is documented as the same test, one point at a time.
      ASSERT_EQ(kv, kernels::point_visible(s.depth, s.v, cx[i], cy[i])) << "cell " << i;
      if (std::fabs(dist - s.range) > kRel * s.range) {
        ASSERT_EQ(ki, dist < s.range) << "in-range bit, cell " << i;
      }
      const bool ev = exact_visible(s, p);
      ++st.cells;
      st.uniform += kind[i] == 0;
      st.exact_visible += ev;
      st.kernel_visible += kv;
      if (kv && !ev) {
        ++st.false_visible;
        st.false_visible_uniform += kind[i] == 0;
        const double closeness = boundary_closeness(s, p);
        st.worst_closeness_of_false_visible = std::max(st.worst_closeness_of_false_visible, closeness);
        if (closeness > 1) {
          ++st.false_visible_beyond_tolerance;
          ADD_FAILURE() << "CONSERVATIVENESS BUG (C1): cell at (" << p.x << ", " << p.y << ") from the sensor, "
                        << "distance " << dist << ", is hidden by exact ray casting but the kernel calls it visible; "
                        << "its nearest boundary is " << closeness << " x the float allowance away (bins " << s.v.bins
                        << ")";
        }
      }
      if (!kv && ev) {
        ++st.false_hidden;
        st.false_hidden_uniform += kind[i] == 0;
        st.false_hidden_near_edge += near_shadow_edge(s, p, s.bin_rad);
        if (clearly_visible(s, p)) {
          ++st.clearly_visible_lost;
          ADD_FAILURE() << "C2: cell at (" << p.x << ", " << p.y << ") from the sensor has a clear wedge of "
                        << s.bin_rad + kAng << " rad up to its distance " << dist << " but the kernel hides it";
        }
      }
    }
}

TEST(KernelVisibility, CellsAgainstExactRayCasting) {
  std::mt19937 rng(7003);
  // Row layouts: 1 cell, short rows, word boundaries, a row wider than the
  // kernel's 1024-cell chunk, many short rows per chunk.
  const int kShapes[][2] = {{1, 1},    {1, 7},    {3, 64},  {2, 65},  {5, 130}, {1, 1024},
                            {2, 1025}, {1, 1500}, {40, 37}, {7, 200}, {16, 64}, {9, 9}};
  CellStats st;
  int scenes = 0;
  for (int idx = 0; idx < 300; ++idx) {
    const Scene s = make_scene(rng, idx);
    const int rows = kShapes[idx % 12][0], cols = kShapes[idx % 12][1];
    const int words = (cols + 63) / 64 + (idx % 5 == 0 ? 1 : 0);  // sometimes a spare word
    SCOPED_TRACE(testing::Message() << "scene " << idx << " bins " << s.v.bins << " rows " << rows << " cols " << cols);
    ASSERT_NO_FATAL_FAILURE(check_cells(s, rng, rows, cols, words, st));
    ++scenes;
  }
  // Rate of C2's premise among the exactly visible cells (informational).
  std::printf("[ cells    ] %d scenes, %ld cells (%ld uniform); exactly visible %ld, kernel visible %ld\n", scenes,
              st.cells, st.uniform, st.exact_visible, st.kernel_visible);
  std::printf(
      "[ cells    ] kernel visible but hidden: %ld (%.4f%% of all, %.4f%% of uniform cells), beyond the float "
      "allowance: %ld; nearest boundary at most %.3g x the allowance away (<= 1 tolerated)\n",
      st.false_visible, 100.0 * st.false_visible / st.cells,
      100.0 * st.false_visible_uniform / std::max(1L, st.uniform), st.false_visible_beyond_tolerance,
      st.worst_closeness_of_false_visible);
  std::printf(
      "[ cells    ] kernel hidden but visible: %ld (%.3f%% of all, %.3f%% of uniform cells; %ld within a bin "
      "of a shadow edge), with a clear one-bin wedge: %ld\n",
      st.false_hidden, 100.0 * st.false_hidden / st.cells, 100.0 * st.false_hidden_uniform / std::max(1L, st.uniform),
      st.false_hidden_near_edge, st.clearly_visible_lost);
  EXPECT_EQ(st.false_visible_beyond_tolerance, 0);
  EXPECT_EQ(st.clearly_visible_lost, 0);
  EXPECT_GT(st.exact_visible, st.cells / 10);  // the scenes are not all dark
}

// ---------------------------------------------------------------------------
// T1, T2: segment_visible and circle_visible.
// ---------------------------------------------------------------------------

// A target seen from the sensor: its bearings from `start` counter-clockwise
// over `span` (< pi), and the target's first point on the ray of each.
struct Target {
  bool is_circle = false;
  Seg g{};
  Circ k{};
  int skip_seg = -1, skip_circ = -1;  // itself, when it is also an occluder
  V2 start;
  double span = 0;
  bool sensor_inside = false;
  V2 point(double a) const {
    const V2 u = rot(start, a);
    if (!is_circle) {
      const V2 e = g.b - g.a;
      return (cross(g.a, e) / cross(u, e)) * u;
    }
    const double along = dot(u, k.c), off = cross(u, k.c);
    return (along - std::sqrt(std::max(0.0, k.rad * k.rad - off * off))) * u;
  }
};

Target make_target(const Seg& g, int skip) {
  Target t;
  t.g = g;
  t.skip_seg = skip;
  V2 a = g.a, b = g.b;
  if (cross(a, b) < 0) std::swap(a, b);
  t.start = unit(a);
  t.span = angle_from(a, b);
  return t;
}
Target make_target(const Circ& k, int skip) {
  Target t;
  t.is_circle = true;
  t.k = k;
  t.skip_circ = skip;
  const double D = norm(k.c);
  t.sensor_inside = D <= k.rad;
  if (!t.sensor_inside) {
    const double half = std::asin(k.rad / D);
    t.start = rot(unit(k.c), -half);
    t.span = 2 * half;
  }
  return t;
}

// Points where two segments / a segment and a circle / two circles meet.
void seg_seg_points(const Seg& p, const Seg& q, std::vector<V2>& out) {
  const V2 e = p.b - p.a, f = q.b - q.a;
  const double den = cross(e, f);
  if (den == 0) return;
  const double t = cross(q.a - p.a, f) / den, u = cross(q.a - p.a, e) / den;
  if (t >= 0 && t <= 1 && u >= 0 && u <= 1) out.push_back(p.a + t * e);
}
void seg_circ_points(const Seg& p, V2 c, double r, std::vector<V2>& out) {
  const V2 e = p.b - p.a, d = p.a - c;
  const double A = dot(e, e), Bh = dot(d, e), C = dot(d, d) - r * r, disc = Bh * Bh - A * C;
  if (disc < 0) return;
  for (double sgn : {-1.0, 1.0}) {
    const double t = (-Bh + sgn * std::sqrt(disc)) / A;
    if (t >= 0 && t <= 1) out.push_back(p.a + t * e);
  }
}
void circ_circ_points(V2 c0, double r0, V2 c1, double r1, std::vector<V2>& out) {
  const double d = norm(c1 - c0);
  if (d == 0 || d > r0 + r1 || d < std::fabs(r0 - r1)) return;
  const double a = (r0 * r0 - r1 * r1 + d * d) / (2 * d), h = std::sqrt(std::max(0.0, r0 * r0 - a * a));
  const V2 u = (1.0 / d) * (c1 - c0), m = c0 + a * u, nrm{-u.y, u.x};
  out.push_back(m + h * nrm);
  out.push_back(m - h * nrm);
}

// Bearings (relative to t.start, inside (0, span)) where what the target's
// ray sees may change: other occluders' shadow edges, where the target meets
// another occluder or the range circle, and the field-of-view edges (also
// widened by one bin, the kernel's documented slack).
std::vector<double> critical_bearings(const Scene& s, const Target& t) {
  std::vector<V2> dirs = s.edges, pts;
  if (!s.full)
    for (double w : {s.half, s.half + s.bin_rad, s.half + s.bin_rad + kAng, s.half - s.bin_rad - kAng}) {
      dirs.push_back(rot(s.h, w));
      dirs.push_back(rot(s.h, -w));
    }
  for (std::size_t i = 0; i < s.segs.size(); ++i) {
    if (static_cast<int>(i) == t.skip_seg) continue;
    if (t.is_circle) seg_circ_points(s.segs[i], t.k.c, t.k.rad, pts);
    else seg_seg_points(t.g, s.segs[i], pts);
  }
  for (std::size_t i = 0; i < s.circs.size(); ++i) {
    if (static_cast<int>(i) == t.skip_circ) continue;
    if (t.is_circle) circ_circ_points(t.k.c, t.k.rad, s.circs[i].c, s.circs[i].rad, pts);
    else seg_circ_points(t.g, s.circs[i].c, s.circs[i].rad, pts);
  }
  if (t.is_circle) circ_circ_points(t.k.c, t.k.rad, V2{}, s.range, pts);
  else seg_circ_points(t.g, V2{}, s.range, pts);
  for (V2 p : pts)
    if (norm(p) > 0) dirs.push_back(unit(p));
  // Bearings closer than kMerge are one: a piece narrower than that (1e-12
  // rad, five decades below float resolution) only appears through rounding
  // (e.g. the target's own end, also an occluder edge, at 1e-17 once FMA
  // contraction rounds the cross product differently), and its midpoint would
  // be a degenerate corner point.
  constexpr double kMerge = 1e-12;
  std::vector<double> a;
  for (V2 d : dirs) {
    const double x = angle_from(t.start, d);
    if (x > kMerge && x < t.span - kMerge) a.push_back(x);
  }
  std::sort(a.begin(), a.end());
  std::vector<double> out = {0.0};
  for (double x : a)
    if (x - out.back() > kMerge) out.push_back(x);
  out.push_back(t.span);
  return out;
}

// Exact: some point of the target is visible (between consecutive critical
// bearings visibility is constant; test one bearing inside each piece).
bool exact_target_visible(const Scene& s, const Target& t, const std::vector<double>& crit) {
  if (t.sensor_inside) return true;
  for (std::size_t i = 0; i + 1 < crit.size(); ++i) {
    if (!(crit[i + 1] > crit[i])) continue;
    if (exact_visible(s, t.point(0.5 * (crit[i] + crit[i + 1])), t.skip_seg, t.skip_circ)) return true;
  }
  return false;
}

// T1's tolerance: a target point that is visible once the float allowances
// and the documented slack are granted (range x (1 + kRel); field of view
// widened by one bin; an occluder only hides it if it still does kRel x the
// scene's largest extent nearer, and kAng to either side).
bool nearly_visible_point(const Scene& s, const Target& t, V2 q) {
  if (!(norm(q) < s.range * (1 + kRel)) || !in_fov(s, q, s.bin_rad + kAng)) return false;
  double scale = norm(q);
  for (const Seg& g : s.segs) scale = std::max(scale, g.scale);
  for (const Circ& k : s.circs) scale = std::max(scale, k.scale);
  const double pull = 1 - kRel * scale / norm(q);  // kRel x the largest extent nearer
  const V2 probes[3] = {pull * q, pull * rot(q, kAng), pull * rot(q, -kAng)};
  for (std::size_t i = 0; i < s.segs.size(); ++i) {
    if (static_cast<int>(i) == t.skip_seg) continue;
    bool hides = true;
    for (V2 p : probes) hides = hides && seg_blocks(s.segs[i], p);
    if (hides) return false;
  }
  for (std::size_t i = 0; i < s.circs.size(); ++i) {
    if (static_cast<int>(i) == t.skip_circ) continue;
    bool hides = true;
    for (V2 p : probes) hides = hides && circ_blocks(s.circs[i], p);
    if (hides) return false;
  }
  return true;
}
bool nearly_visible_target(const Scene& s, const Target& t, const std::vector<double>& crit) {
  std::vector<double> probe;
  for (std::size_t i = 0; i + 1 < crit.size(); ++i) probe.push_back(0.5 * (crit[i] + crit[i + 1]));
  for (double c : crit)
    for (double o : {1e-9, 1e-7, 1e-6, 5e-6})
      for (double x : {c - o, c + o})
        if (x > 0 && x < t.span) probe.push_back(x);
  for (double a : probe)
    if (nearly_visible_point(s, t, t.point(a))) return true;
  return false;
}
// T2's premise: a target point with a clear wedge of one bin (+ kAng) up to
// its distance, inside range and field of view by the margins.
bool clearly_visible_target(const Scene& s, const Target& t, const std::vector<double>& crit) {
  if (t.span <= 2 * kAng) return false;
  std::vector<double> probe;
  for (std::size_t i = 0; i + 1 < crit.size(); ++i) probe.push_back(0.5 * (crit[i] + crit[i + 1]));
  for (int j = 0; j <= 32; ++j) probe.push_back(kAng + (t.span - 2 * kAng) * j / 32.0);
  for (double a : probe) {
    if (a < kAng || a > t.span - kAng) continue;
    const V2 q = t.point(a);
    const double r = norm(q);
    if (!(r < s.range * (1 - kRel)) || !in_fov(s, q, -(s.bin_rad + kAng))) continue;
    if (wedge_clearance(s, unit(q), s.bin_rad + kAng, t.skip_seg, t.skip_circ) > r * (1 + kRel)) return true;
  }
  return false;
}

// How far (in bins of 8/B rad) the target's nearest point lies outside the
// field of view (0: some point is inside), for the failure messages.
double fov_excess_bins(const Scene& s, const Target& t, const std::vector<double>& crit) {
  if (s.full || t.sensor_inside) return 0;
  double m = kInf;
  std::vector<double> probe = crit;
  for (int j = 0; j <= 64; ++j) probe.push_back(t.span * j / 64.0);
  for (double a : probe) m = std::min(m, std::max(0.0, std::fabs(angle_from(s.h, t.point(a))) - s.half));
  return m / s.bin_rad;
}

struct TargetStats {
  long targets = 0, circles = 0, exact_visible = 0, kernel_visible = 0;
  long false_visible = 0, false_visible_beyond_tolerance = 0;
  long false_hidden = 0, clearly_visible_lost = 0;
};

void check_target(const Scene& s, const Target& t, TargetStats& st) {
  const bool kv = t.is_circle ? kernels::circle_visible(s.depth, s.v, t.k.cx, t.k.cy, t.k.r)
                              : kernels::segment_visible(s.depth, s.v, t.g.ax, t.g.ay, t.g.bx, t.g.by);
  const std::vector<double> crit = t.sensor_inside ? std::vector<double>{} : critical_bearings(s, t);
  const bool ev = exact_target_visible(s, t, crit);
  ++st.targets;
  st.circles += t.is_circle;
  st.kernel_visible += kv;
  st.exact_visible += ev;
  const auto describe = [&] {
    testing::Message m;
    if (t.is_circle) m << "circle (" << t.k.c.x << ", " << t.k.c.y << ") r " << t.k.rad;
    else m << "segment (" << t.g.a.x << ", " << t.g.a.y << ") - (" << t.g.b.x << ", " << t.g.b.y << ")";
    m << " from the sensor" << (t.skip_seg >= 0 || t.skip_circ >= 0 ? " (also an occluder)" : "") << ", bins "
      << s.v.bins << ", fov " << (s.full ? 360.0 : 2 * s.half * 180 / kPi) << " deg";
    return m;
  };
  if (kv && !ev) {
    ++st.false_visible;
    if (!nearly_visible_target(s, t, crit)) {
      ++st.false_visible_beyond_tolerance;
      ADD_FAILURE() << "CONSERVATIVENESS BUG (T1): the kernel calls visible a target no part of which is visible, "
                       "beyond the float allowance and the documented one-bin slack: "
                    << describe() << "; its nearest point is " << fov_excess_bins(s, t, crit)
                    << " bins (8/B rad) outside the field of view";
    }
  }
  if (!kv && ev) {
    ++st.false_hidden;
    if (clearly_visible_target(s, t, crit)) {
      ++st.clearly_visible_lost;
      ADD_FAILURE() << "T2: a target point has a clear one-bin wedge but the kernel hides the target: " << describe();
    }
  }
}

void check_targets(const Scene& s, TargetStats& st) {
  for (std::size_t i = 0; i < s.segs.size(); ++i) check_target(s, make_target(s.segs[i], static_cast<int>(i)), st);
  for (std::size_t i = 0; i < s.circs.size(); ++i) check_target(s, make_target(s.circs[i], static_cast<int>(i)), st);
  for (const Seg& g : s.extra_segs) check_target(s, make_target(g, -1), st);
  for (const Circ& k : s.extra_circs) check_target(s, make_target(k, -1), st);
}

TEST(KernelVisibility, TargetsAgainstExactRayCasting) {
  std::mt19937 rng(7004);
  TargetStats st;
  for (int idx = 0; idx < 400; ++idx) {
    const Scene s = make_scene(rng, idx);
    SCOPED_TRACE(testing::Message() << "scene " << idx);
    check_targets(s, st);
  }
  std::printf(
      "[ targets  ] %ld targets (%ld circles); exactly visible %ld, kernel visible %ld; kernel visible but "
      "hidden %ld (%.3f%%, beyond tolerance %ld); kernel hidden but visible %ld (%.3f%%, with a clear "
      "one-bin wedge %ld)\n",
      st.targets, st.circles, st.exact_visible, st.kernel_visible, st.false_visible,
      100.0 * st.false_visible / st.targets, st.false_visible_beyond_tolerance, st.false_hidden,
      100.0 * st.false_hidden / st.targets, st.clearly_visible_lost);
  // A bug these expectations found, since fixed: with a field of view below
  // 360 degrees some targets lying wholly outside it, by more than a bin,
  // were reported visible, because bin_in_fov() added its slack 8/B to the
  // cosine instead of half a bin to the angle (fov_bin_threshold() now does
  // the latter; SegmentOutsideANarrowFieldOfViewIsNotVisible is the minimal
  // case).
  EXPECT_EQ(st.false_visible_beyond_tolerance, 0);
  EXPECT_EQ(st.clearly_visible_lost, 0);
}

// circle_in_view (visibility.hpp): true only when every point of the disc is
// visible by exact ray casting (within float tolerance of a boundary), on the
// random scenes; the hand cases below show it is not always false.
TEST(KernelVisibility, CircleInViewOnlyWhenEveryPointIsVisible) {
  std::mt19937 rng(7011);
  long in_view = 0, discs = 0;
  for (int idx = 0; idx < 300; ++idx) {
    const Scene s = make_scene(rng, idx);
    SCOPED_TRACE(testing::Message() << "scene " << idx << " bins " << s.v.bins);
    for (int k = 0; k < 40; ++k) {
      const V2 c = random_place(rng, s.range, 0.02, 1.1);
      const double r = log_uniform(rng, 0.05, 15.0);
      const float fx = fl(s.v.sx + c.x), fy = fl(s.v.sy + c.y), fr = fl(r);
      ++discs;
      if (!kernels::circle_in_view(s.depth, s.v, fx, fy, fr)) continue;
      ++in_view;
      const V2 cc{static_cast<double>(fx) - s.v.sx, static_cast<double>(fy) - s.v.sy};
      // The boundary and four inner rings, 64 points each, and the centre.
      for (int ring = 0; ring <= 4; ++ring)
        for (int j = 0; j < (ring == 0 ? 1 : 64); ++j) {
          const V2 p = cc + (fr * ring / 4.0) * polar(1.0, 2 * kPi * j / 64.0);
          if (!exact_visible(s, p) && boundary_closeness(s, p) > 1)
            ADD_FAILURE() << "disc at (" << cc.x << ", " << cc.y << ") radius " << fr
                          << " is called in view, but its point (" << p.x << ", " << p.y << ") is hidden";
        }
    }
  }
  // Both answers occur often enough for the check to mean something.
  EXPECT_GT(in_view, discs / 50) << in_view << " of " << discs;
  EXPECT_LT(in_view, discs / 2) << in_view << " of " << discs;
}

TEST(KernelVisibility, CircleInViewHandCases) {
  PolarView v;
  v.range_m = 60;
  v.bins = kernels::bins_for(v.range_m, 0.125f);
  std::vector<float> depth(static_cast<std::size_t>(v.bins));
  kernels::depth_clear(depth, v);
  EXPECT_TRUE(kernels::circle_in_view(depth, v, 20, 0, 2));
  EXPECT_FALSE(kernels::circle_in_view(depth, v, 58.5, 0, 2));  // reaches past the range
  EXPECT_FALSE(kernels::circle_in_view(depth, v, 1, 0, 2));     // the sensor inside it
  // A post at 10 m hides part of the disc behind it, not a disc beside it.
  kernels::depth_add_circle(depth, {}, v, 10, 0.5f, 0.2f, 1);
  EXPECT_FALSE(kernels::circle_in_view(depth, v, 20, 0, 2));
  EXPECT_TRUE(kernels::circle_in_view(depth, v, 0, 20, 2));
  // A disc nearer than the post, in its bins, is in view.
  EXPECT_TRUE(kernels::circle_in_view(depth, v, 5, 0.25f, 0.5f));
  // A field of view of 90 degrees ahead: a disc across its edge is not in view.
  kernels::depth_clear(depth, v);
  v.cos_half_fov = std::cos(static_cast<float>(kPi) / 4);
  EXPECT_TRUE(kernels::circle_in_view(depth, v, 20, 0, 2));
  EXPECT_FALSE(kernels::circle_in_view(depth, v, 20, 20, 2));
}

// Narrow fields of view (10 to 60 degrees), discs near the heading and
// near the edge: a disc called in view has every sampled point inside by
// the kernel's own point test (the bug: float acos near 1 let discs reach
// 1e-4 rad past a 20 degree edge).
TEST(KernelVisibility, CircleInViewStaysInsideNarrowFieldsOfView) {
  std::mt19937 rng(7013);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  PolarView v;
  v.range_m = 60;
  v.bins = kernels::bins_for(v.range_m, 0.125f);
  std::vector<float> depth(static_cast<std::size_t>(v.bins));
  kernels::depth_clear(depth, v);
  long in_view = 0;
  for (int k = 0; k < 4000; ++k) {
    const double heading = 2 * kPi * u01(rng), half = (5 + 25 * u01(rng)) * kPi / 180;
    v.hx = fl(std::cos(heading));
    v.hy = fl(std::sin(heading));
    v.cos_half_fov = fl(std::cos(half));
    const double dist = 5 + 50 * u01(rng), edge = 2e-3 * (u01(rng) - 0.5), near = 1e-3 * (u01(rng) - 0.5);
    // Even k: a small disc whose edge lies within 1e-3 rad of the field of
    // view's edge. Odd k: a disc centred within 5e-4 rad of the heading whose
    // edge lies there (where acos of the centre's cosine is least precise).
    double r = 0.05 + 2 * u01(rng), bearing = heading + half - std::asin(std::min(1.0, r / dist)) + edge;
    if (k % 2) {
      bearing = heading + near;
      r = dist * std::sin(std::max(0.0, half - std::fabs(near) + edge));
    }
    const float cx = fl(dist * std::cos(bearing)), cy = fl(dist * std::sin(bearing)), fr = fl(r);
    if (!kernels::circle_in_view(depth, v, cx, cy, fr)) continue;
    ++in_view;
    for (int ring = 1; ring <= 4; ++ring)
      for (int j = 0; j < 64; ++j) {
        const float px = fl(cx + fr * ring / 4.0 * std::cos(2 * kPi * j / 64.0));
        const float py = fl(cy + fr * ring / 4.0 * std::sin(2 * kPi * j / 64.0));
        if (!kernels::point_visible(depth, v, px, py))
          ADD_FAILURE() << "disc at (" << cx << ", " << cy << ") radius " << fr << " in view, point (" << px << ", "
                        << py << ") outside a field of view of " << 2 * half << " rad";
      }
  }
  EXPECT_GT(in_view, 500);
}

// The minimal case of the bug above (T1): 64 bins (8/B = 0.125 rad = 7.2
// deg), a 16 degree field of view (half 8 deg), a segment at bearings 24-28
// degrees and a circle at 26 degrees: 16-20 degrees outside the field of
// view. They fall in bins 4 (18.4-24.4 deg) and 5 (24.4-31.0 deg), which lie
// wholly outside it, yet both bins count as in view: their centres (21.4 and
// 27.6 deg) pass cos >= cos(8 deg) - 8/64 = 0.865, which admits centres up to
// 30.1 deg. Fixed by comparing angles (the bin centre against half fov +
// half a bin, 4/B rad: fov_bin_threshold()); this test keeps it fixed.
TEST(KernelVisibility, SegmentOutsideANarrowFieldOfViewIsNotVisible) {
  PolarView v;
  v.bins = 64;
  v.range_m = 60;
  v.hx = 1;
  v.hy = 0;
  v.cos_half_fov = std::cos(8.0f * static_cast<float>(kPi) / 180.0f);
  const auto at = [](double deg, double r) { return polar(r, deg * kPi / 180); };
  const V2 a = at(24, 10), b = at(28, 10), c = at(26, 8);
  // Each target alone, as its own occluder (as in the engine).
  std::vector<float> ds(64), dc(64);
  kernels::depth_clear(ds, v);
  kernels::depth_clear(dc, v);
  kernels::depth_add_segment(ds, {}, v, fl(a.x), fl(a.y), fl(b.x), fl(b.y), 0);
  kernels::depth_add_circle(dc, {}, v, fl(c.x), fl(c.y), 0.3f, 1);
  // A cell at those bearings is (correctly) outside the field of view.
  EXPECT_FALSE(kernels::point_visible(ds, v, fl(0.5 * a.x), fl(0.5 * a.y)));
  EXPECT_FALSE(kernels::segment_visible(ds, v, fl(a.x), fl(a.y), fl(b.x), fl(b.y)))
      << "bin_in_fov() slack in cosine units again (see above)";
  EXPECT_FALSE(kernels::circle_visible(dc, v, fl(c.x), fl(c.y), 0.3f))
      << "bin_in_fov() slack in cosine units again (see above)";
  // The premise: the same targets turned into the field of view are visible.
  const V2 a2 = at(-2, 10), b2 = at(2, 10), c2 = at(0, 8);
  kernels::depth_clear(ds, v);
  kernels::depth_clear(dc, v);
  kernels::depth_add_segment(ds, {}, v, fl(a2.x), fl(a2.y), fl(b2.x), fl(b2.y), 0);
  kernels::depth_add_circle(dc, {}, v, fl(c2.x), fl(c2.y), 0.3f, 1);
  EXPECT_TRUE(kernels::segment_visible(ds, v, fl(a2.x), fl(a2.y), fl(b2.x), fl(b2.y)));
  EXPECT_TRUE(kernels::circle_visible(dc, v, fl(c2.x), fl(c2.y), 0.3f));
}

}  // namespace
}  // namespace umbra
