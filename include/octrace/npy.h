// NumPy .npy files for the `trace` interface: rays in, hits out (README, "The command line").
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "octrace/device/ray.h"

namespace octrace::io {

/// Reads rays: an array of shape (N, 8), ox oy oz tmin dx dy dz tmax, or (N, 6), ox oy oz dx
/// dy dz (tmin = 0, tmax = inf); float32 as it is, float64 rounded to float32 once; C or
/// Fortran order. `converted`, when given, says what was converted (empty: nothing, the file
/// was float32 (N, 8) in C order and was copied as it is).
std::vector<Ray> read_rays_npy(const std::string& path, std::string* converted = nullptr);
/// The same over bytes already in memory; `name` is used in messages.
std::vector<Ray> parse_rays_npy(const std::string& name, const std::string& bytes, std::string* converted = nullptr);
/// Reads one triangle index per ray (`count` of them): int32 or int64, shape (count,), each
/// -1 (none) or below `triangles`; what `trace --skip` reads (TraceOptions::skip_prims).
std::vector<int32_t> read_prims_npy(const std::string& path, size_t count, size_t triangles);
/// The same over bytes already in memory; `name` is used in messages.
std::vector<int32_t> parse_prims_npy(const std::string& name, const std::string& bytes, size_t count, size_t triangles);
/// Optional fields of each hit, after t, prim, u, v: the geometric normal ('nx', 'ny', 'nz',
/// unit length, zero on a miss) and the file's face ('face', -1 on a miss).
struct HitFields {
  const std::vector<Vec3>* normals = nullptr;
  const std::vector<int32_t>* faces = nullptr;
};
/// Writes hits as the structured array [('t','<f4'),('prim','<i4'),('u','<f4'),('v','<f4')],
/// and the fields asked for after them.
void write_hits_npy(const std::string& path, const std::vector<Hit>& hits, const HitFields& fields = {});
/// Writes rays as a (N, 8) float32 array.
void write_rays_npy(const std::string& path, const std::vector<Ray>& rays);

}  // namespace octrace::io
