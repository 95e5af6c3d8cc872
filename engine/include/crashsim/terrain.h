// What a wheel needs to know about the ground under it. The road mesh implements this;
// tests may use analytic terrains.
#pragma once
#include "crashsim/types.h"

namespace crashsim {

struct SurfaceFriction {
  double mu_long_peak = 0.9;
  double mu_long_slide = 0.75;
  double mu_lat_peak = 0.9;
  double mu_lat_slide = 0.75;
  double slip_peak = 0.15;  // longitudinal slip ratio at mu_long_peak
};

struct TerrainSample {
  double z = 0.0;          // surface height, m
  Vec3 normal{0, 0, 1};    // unit upward surface normal
  SurfaceFriction friction;
  int surface = -1;        // index into the road's surface names, -1 if unknown
  bool on_mesh = true;     // false when the point is served by the off-road fallback
  // Out: the mesh element the point lies in (-1: none). In: where sample() may look first; any value is safe
  // and the result does not depend on it, so a wheel passes its last sample back to save the search.
  int element = -1;
};

class Terrain {
 public:
  virtual ~Terrain() = default;
  // Fills `out` for the point (x, y); returns false when there is no ground there at all.
  // Must be thread-safe and must not allocate.
  virtual bool sample(double x, double y, TerrainSample& out) const = 0;
  // True when a and b are elements across one edge whose every point of a segment between them samples on one
  // plane, so that the footprint needs no midpoint check there (the road mesh knows it; false: not known).
  virtual bool planar_between(int a, int b) const {
    (void)a, (void)b;
    return false;
  }
};

}  // namespace crashsim
