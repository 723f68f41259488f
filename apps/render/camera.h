// A pinhole camera, framing a box by default.
#pragma once
#include <cstdint>
#include <vector>

#include "octrace/device/ray.h"

namespace octrace {

struct Camera {
  Vec3 eye{0, 0, 1}, target{0, 0, 0}, up{0, 1, 0};
  float fov_degrees = 40.0f;  ///< vertical field of view
  uint32_t width = 1024, height = 1024;
};

/// Looks at the box's center from the front (+z), a little from the right and above, far
/// enough that the whole bounding sphere fits in the field of view.
Camera frame_box(Vec3 lo, Vec3 hi, float fov_degrees, uint32_t width, uint32_t height);

/// The up vector primary_rays() uses: the camera's own or, where it is zero or parallel to the
/// view direction (a view from straight above), the world axis least aligned with the view.
/// Throws octrace::Error when the eye is the target (no view direction) or a vector is not
/// finite.
Vec3 usable_up(const Camera& camera);

/// v scaled to unit length.
Vec3 normalized(Vec3 v);

/// One primary ray per pixel, row by row from the top, through pixel centers.
std::vector<Ray> primary_rays(const Camera& camera);

}  // namespace octrace
