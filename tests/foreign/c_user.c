/* A C program writing a two-primitive trace through ploc_trace_c.h (linked with c_api.cpp). */
#include <stdio.h>

#include "ploc_trace_c.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  int32_t order[2] = {1, 0}, nn[2] = {1, 0};
  ploc_trace_writer* w = ploc_trace_open(argv[1], 2);
  if (!w || ploc_trace_meta_string(w, "execution", "c_user.c") || ploc_trace_array_i32(w, "sort/order", order, 2, 0) ||
      ploc_trace_iteration(w, 2, NULL, nn, NULL, NULL, NULL) || ploc_trace_finish(w)) {
    fprintf(stderr, "c_user: %s\n", ploc_trace_error());
    return 1;
  }
  return 0;
}
