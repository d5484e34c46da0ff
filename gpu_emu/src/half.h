// IEEE 754 binary16 conversions (common/half.h), for FP16 textures and render targets.
#pragma once

#include "common/half.h"

namespace cf::gpu {
using cf::floatToHalf;
using cf::halfToFloat;
}  // namespace cf::gpu
