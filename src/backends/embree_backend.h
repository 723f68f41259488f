// Embree 3 (Debian's libembree-dev) as a baseline backend, when octrace is built with it.
#pragma once
#include <memory>

#include "octrace/backend.h"

namespace octrace {

bool embree_available();
/// Robust mode, high build quality; `packets` traces 8 rays per call (rtcIntersect8).
std::unique_ptr<Accelerator> make_embree_accelerator(const Mesh& mesh, bool packets);

}  // namespace octrace
