/* ploc_trace_c.h: the C ABI of ploc_trace.h, for C (or any FFI). Build one C++ translation unit with
 *     #define PLOC_TRACE_C_API
 *     #include "ploc_trace.h"
 * and link it; then include this header from C. Each call returns 0, or -1 with ploc_trace_error()
 * saying why. ploc_trace_finish frees the writer; ploc_trace_abandon frees it and leaves no file. */
#ifndef PLOC_TRACE_C_H
#define PLOC_TRACE_C_H
#include <stdint.h>
#ifdef __cplusplus
extern "C" {
#endif
typedef struct ploc_trace_writer ploc_trace_writer;
const char* ploc_trace_error(void);
ploc_trace_writer* ploc_trace_open(const char* path, uint64_t primitives);
int ploc_trace_meta_raw(ploc_trace_writer* w, const char* key, const char* json);
int ploc_trace_meta_string(ploc_trace_writer* w, const char* key, const char* value);
int ploc_trace_array_i32(ploc_trace_writer* w, const char* name, const int32_t* data, uint64_t rows, uint64_t cols);
int ploc_trace_array_f32(ploc_trace_writer* w, const char* name, const float* data, uint64_t rows, uint64_t cols);
int ploc_trace_array_u64(ploc_trace_writer* w, const char* name, const uint64_t* data, uint64_t rows);
int ploc_trace_iteration(ploc_trace_writer* w, uint64_t count, const int32_t* clusters, const int32_t* nn, const float* distance,
                         const int32_t* new_node, const int32_t* next_position);
int ploc_trace_finish(ploc_trace_writer* w);
void ploc_trace_abandon(ploc_trace_writer* w);
#ifdef __cplusplus
}
#endif
#endif
