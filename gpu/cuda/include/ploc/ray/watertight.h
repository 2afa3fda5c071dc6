// Watertight ray/triangle intersection (Woop, Benthin and Wald, "Watertight Ray/Triangle
// Intersection", JCGT 2(1), 2013) and the padded slab test, mirrored operation for operation
// from reference/tools/metrics/triangle.py and traversal.py, so both traversals report the same hits
// and the same counts.
//
// The ray is sheared onto the +z axis (kz: the largest |direction| component, the first on
// ties; kx, ky the next two, swapped when d[kz] < 0 to keep the winding). The sheared vertices'
// 2D edge functions U, V, W decide the hit: all of one sign (zero included, so a ray through an
// edge shared by two triangles hits at least one of them), and det = U + V + W != 0. Where an
// edge function rounds to exactly 0 the paper's fallback recomputes in double, where products of
// float32 values are exact. Boxes are tested in double, padded by 2^-18 of the scene's magnitude:
// the float32 triangle test may accept a ray grazing an edge by a rounding error, and the box
// must not reject it first.
#pragma once

#include <cmath>
#include <cstdint>

#include "../system.h"

PLOC_DETAIL_BEGIN

struct Ray {
  float org[3];
  double org64[3], inv[3];
  int kx, ky, kz;
  float sx, sy, sz;
};

constexpr double kNoDivision = 1e300;  // traversal.FAR: stands in for 1/0

PLOC_HD Ray make_ray(const float* o, const float* d) {
  Ray r;
  for (int a = 0; a < 3; ++a) {
    r.org[a] = o[a];
    r.org64[a] = o[a];
    r.inv[a] = d[a] == 0.0f ? kNoDivision : 1.0 / static_cast<double>(d[a]);
  }
  int kz = 0;
  if (fabsf(d[1]) > fabsf(d[kz])) kz = 1;
  if (fabsf(d[2]) > fabsf(d[kz])) kz = 2;
  int kx = kz + 1 == 3 ? 0 : kz + 1;
  int ky = kx + 1 == 3 ? 0 : kx + 1;
  if (d[kz] < 0.0f) {
    const int t = kx;
    kx = ky;
    ky = t;
  }
  r.kx = kx;
  r.ky = ky;
  r.kz = kz;
  r.sx = d[kx] / d[kz];
  r.sy = d[ky] / d[kz];
  r.sz = 1.0f / d[kz];
  return r;
}

// triangle._distance: t from the edge functions, or inf for a miss (also behind the origin).
template <class T>
PLOC_HD float hit_distance(T u, T v, T w, T z0, T z1, T z2) {
  const bool inside = !((u < 0 || v < 0 || w < 0) && (u > 0 || v > 0 || w > 0));
  const T det = u + v + w;
  const T t_scaled = u * z0 + v * z1 + w * z2;
  if (!inside || det == 0) return INFINITY;
  const float t = static_cast<float>(t_scaled / det);
  return t >= 0.0f ? t : INFINITY;
}

// The triangle's distance along the ray (9 floats: v0, v1, v2), inf for a miss.
PLOC_HD float intersect_triangle(const Ray& r, const float* v) {
  float x[3], y[3], z[3];
  for (int k = 0; k < 3; ++k) {
    const float pk[3] = {v[3 * k] - r.org[0], v[3 * k + 1] - r.org[1], v[3 * k + 2] - r.org[2]};
    const float px = pk[r.kx], py = pk[r.ky], pz = pk[r.kz];
    x[k] = px - r.sx * pz;
    y[k] = py - r.sy * pz;
    z[k] = r.sz * pz;
  }
  const float u = x[2] * y[1] - y[2] * x[1];
  const float w_v = x[0] * y[2] - y[0] * x[2];
  const float w = x[1] * y[0] - y[1] * x[0];
  if (u == 0.0f || w_v == 0.0f || w == 0.0f) {
    const double X0 = x[0], X1 = x[1], X2 = x[2], Y0 = y[0], Y1 = y[1], Y2 = y[2];
    return hit_distance<double>(X2 * Y1 - Y2 * X1, X0 * Y2 - Y0 * X2, X1 * Y0 - Y1 * X0, z[0], z[1], z[2]);
  }
  return hit_distance<float>(u, w_v, w, z[0], z[1], z[2]);
}

// traversal.slab: the entry distance into the padded box, and whether the ray meets it before
// the closest hit so far.
PLOC_HD bool enter_box(const Ray& r, const float* lo, const float* hi, double pad, float t_best, double& near) {
  double entry = -INFINITY, exit = INFINITY;
  for (int a = 0; a < 3; ++a) {
    const double t0 = ((static_cast<double>(lo[a]) - pad) - r.org64[a]) * r.inv[a];
    const double t1 = ((static_cast<double>(hi[a]) + pad) - r.org64[a]) * r.inv[a];
    const double nearer = t0 < t1 ? t0 : t1, farther = t0 > t1 ? t0 : t1;
    entry = nearer > entry ? nearer : entry;
    exit = farther < exit ? farther : exit;
  }
  near = entry > 0.0 ? entry : 0.0;
  return near <= exit && near <= static_cast<double>(t_best);
}

PLOC_DETAIL_END
