#pragma once
// Moved to standcal/common/result.hpp (every layer includes it without the
// drivers); kept so existing includes keep compiling.
#include "standcal/common/result.hpp"
