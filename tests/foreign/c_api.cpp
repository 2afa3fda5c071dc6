// The C ABI of ploc_trace.h, compiled once for tests/foreign/c_user.c.
#define PLOC_TRACE_C_API
#include "ploc_trace.h"
