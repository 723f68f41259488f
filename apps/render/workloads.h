// The ray sets `octrace bench` measures: primary rays from the default camera, and secondary
// rays leaving the primary hit points (shadow, ambient occlusion, diffuse bounce).
#pragma once
#include <string>
#include <vector>

#include "octrace/device/query.h"
#include "octrace/device/ray.h"
#include "octrace/mesh.h"

namespace octrace {

struct Workload {
  std::string name;
  Query query;
  std::vector<Ray> rays;
  std::vector<uint32_t> pixel;  ///< the primary ray (the image's pixel, row-major) each ray comes from
};

/// Names: primary, shadow, ao, diffuse, random. `hits` are the primary rays' answers; secondary rays
/// start at each hit point (tmin = 1e-4 of the scene's size, so they do not hit their own
/// triangle), shadow rays toward a point light above and right of the camera (any-hit, up to
/// the light), ao and diffuse rays cosine-distributed about the normal facing the viewer
/// (ao: any-hit within 1/10 of the scene's size; diffuse: nearest hit, unbounded), one per hit;
/// random rays, one per pixel, from points uniform in the triangles' box in uniform directions
/// (nearest hit, unbounded).
Workload make_workload(const std::string& name, const Mesh& mesh, const std::vector<Ray>& primary, const std::vector<Hit>& hits,
                       Vec3 eye, uint32_t seed = 1);

bool is_workload_name(const std::string& name);

}  // namespace octrace
