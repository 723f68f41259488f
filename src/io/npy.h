// NumPy .npy files for the `trace` interface: rays in, hits out (DEVELOPERS.md).
#pragma once
#include <string>
#include <vector>

#include "octrace/device/ray.h"

namespace octrace::io {

/// Reads a float32 little-endian C-order array of shape (N, 8): ox oy oz tmin dx dy dz tmax.
std::vector<Ray> read_rays_npy(const std::string& path);
/// The same over bytes already in memory; `name` is used in messages.
std::vector<Ray> parse_rays_npy(const std::string& name, const std::string& bytes);
/// Writes hits as the structured array [('t','<f4'),('prim','<i4'),('u','<f4'),('v','<f4')].
void write_hits_npy(const std::string& path, const std::vector<Hit>& hits);
/// Writes rays as a (N, 8) float32 array.
void write_rays_npy(const std::string& path, const std::vector<Ray>& rays);

}  // namespace octrace::io
