// Closest-hit ray traversal of the canonical BVH (reference/spec/bvh.py layout), one ray per thread:
// an OpenMP thread on the native backend, a CUDA thread on the GPU, the same functor for both.
//
// The ordered stack traversal of reference/tools/metrics/traversal.py (Aila and Laine 2009), step for
// step, so the counts agree with it exactly: a node is *visited* when it is popped while its
// entry distance is still <= the closest hit so far (the root included); an interior visit tests
// both children's boxes and pushes those hit, the farther first, so the nearer pops next; a leaf
// visit tests its primitives in order, and only a strictly closer hit replaces the best, so on
// equal distances the first primitive tested is kept.
#pragma once

#include <cstdint>

#include "../ray/watertight.h"
#include "../system.h"

PLOC_DETAIL_BEGIN

// Entries of the per-ray stack: a tree deeper than this is reported, never silently cut.
constexpr int kTraversalStack = 192;

struct TraverseRays {
  const float* lo;
  const float* hi;
  const int32_t* left;
  const int32_t* right;
  const int32_t* first;
  const int32_t* count;
  const int32_t* prims;
  const float* triangles;
  const float* origins;
  const float* directions;
  float t_max;
  double pad;
  float* t_out;
  int32_t* prim_out;
  int32_t* visits_out;
  int32_t* tests_out;  // -1: the tree is deeper than the stack (the wrapper raises)

  PLOC_HD void operator()(int64_t ray) const {
    const Ray r = make_ray(origins + 3 * ray, directions + 3 * ray);
    float t_best = t_max;
    int32_t hit = -1, visits = 0, tests = 0;
    int32_t stack_node[kTraversalStack];
    double stack_t[kTraversalStack];
    int sp = 0;
    double near = 0;
    if (enter_box(r, lo, hi, pad, t_best, near)) {
      stack_node[0] = 0;
      stack_t[0] = near;
      sp = 1;
    }
    while (sp > 0) {
      --sp;
      const int32_t v = stack_node[sp];
      if (!(stack_t[sp] <= static_cast<double>(t_best))) continue;
      ++visits;
      if (left[v] >= 0) {
        const int32_t a = left[v], b = right[v];
        double ta = 0, tb = 0;
        // 3·id in 64 bits: past 2^31 from about 716M nodes (358M primitives) on
        const int64_t ra = 3 * static_cast<int64_t>(a), rb = 3 * static_cast<int64_t>(b);
        const bool ha = enter_box(r, lo + ra, hi + ra, pad, t_best, ta);
        const bool hb = enter_box(r, lo + rb, hi + rb, pad, t_best, tb);
        if (sp + 2 > kTraversalStack) {
          tests = -1;
          break;
        }
        const bool a_first = ta <= tb;
        if (ha && hb) {
          stack_node[sp] = a_first ? b : a;
          stack_t[sp] = a_first ? tb : ta;
          stack_node[sp + 1] = a_first ? a : b;
          stack_t[sp + 1] = a_first ? ta : tb;
          sp += 2;
        } else if (ha || hb) {
          stack_node[sp] = ha ? a : b;
          stack_t[sp] = ha ? ta : tb;
          sp += 1;
        }
      } else {
        for (int32_t k = first[v]; k < first[v] + count[v]; ++k) {
          ++tests;
          const float t = intersect_triangle(r, triangles + 9 * static_cast<int64_t>(prims[k]));
          if (t < t_best) {
            t_best = t;
            hit = prims[k];
          }
        }
      }
    }
    t_out[ray] = hit >= 0 ? t_best : INFINITY;
    prim_out[ray] = hit;
    visits_out[ray] = visits;
    tests_out[ray] = tests;
  }
};

PLOC_DETAIL_END
