// What an accelerator reports of the structure it holds, shared by the CPU backends and the GPU
// backends that upload the same structures: bytes per array and milliseconds per build stage.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "octrace/backend.h"
#include "octrace/bvh.h"

namespace octrace {

std::vector<MemoryUse> memory_use(const Octree& octree);
std::vector<MemoryUse> memory_use(const Bvh& bvh);
std::vector<std::pair<std::string, double>> build_stages(const Octree& octree);
std::vector<std::pair<std::string, double>> build_stages(const Bvh& bvh);

}  // namespace octrace
