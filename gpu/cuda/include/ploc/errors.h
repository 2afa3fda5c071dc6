// Errors the library throws. Bad input and bad parameters are std::invalid_argument (the Python
// wrapper rejects them earlier, with the reference's messages); device failures are DeviceError,
// which says what the library was doing and what CUDA answered. Every buffer is owned by an
// RAII object, so nothing leaks when a build throws halfway.
#pragma once

#include <stdexcept>
#include <string>

#include "system.h"

PLOC_NAMESPACE_BEGIN

struct DeviceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The device ran out of memory: the message names the allocation and its size.
struct OutOfMemory : DeviceError {
  using DeviceError::DeviceError;
};

PLOC_NAMESPACE_END
