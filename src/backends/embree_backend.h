// Embree 3 (Debian's libembree-dev) as a baseline backend, when octrace is built with it.
#pragma once
#include "octrace/backend.h"

namespace octrace {

bool embree_available();

}  // namespace octrace
