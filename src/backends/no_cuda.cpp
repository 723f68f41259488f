// This octrace was built without a CUDA compiler: the GPU backends say so.
#include "cuda_backend.h"
#include "octrace/error.h"

namespace octrace {

namespace {
constexpr const char* kWithoutCuda = "octrace was built without CUDA (CMake found no CUDA compiler: install the CUDA toolkit and rebuild)";
}

bool cuda_available(std::string* why) {
  if (why) *why = kWithoutCuda;
  return false;
}

std::unique_ptr<Accelerator> make_cuda_accelerator(Backend backend, const Mesh&, const OctreeOptions&, const CudaLaunch&) {
  throw Error("backend '" + backend_name(backend) + "' is not available: " + kWithoutCuda);
}

}  // namespace octrace
