// Meshes with known answers, built in code: icospheres with radial displacement, grids, cubes.
#pragma once

#include "vantage/engine/mesh/mesh.hpp"

#include <functional>

namespace vantage::test {

/// Splits every triangle into four at its edge midpoints, `rounds` times; with `onUnitSphere`
/// the new vertices are pushed out to the unit sphere.
void subdivideMidpoints(engine::TriangleMesh&, int rounds, bool onUnitSphere = false);

/// Unit icosphere: 12 vertices subdivided `levels` times (10·4^levels + 2 vertices).
engine::TriangleMesh icosphere(int levels);

/// Each vertex of a unit sphere moved to radius(direction) along its direction.
engine::TriangleMesh displacedSphere(int levels, const std::function<float(engine::Vec3f)>& radius);

/// A flat n × n grid of unit spacing in the XY plane.
engine::TriangleMesh grid(int n);

/// An axis-aligned unit cube, each face an n × n grid.
engine::TriangleMesh cube(int n);

/// Angle in radians between a direction and a point seen from the origin.
float angleTo(engine::Vec3f axis, engine::Vec3f p);

/// A Gaussian bump of `height` and angular `width` (radians) around `axis`, for displacedSphere.
float bump(engine::Vec3f p, engine::Vec3f axis, float height, float width);

/// Pearson correlation of two equally long sequences.
double pearson(const std::vector<float>& a, const std::vector<float>& b);

}  // namespace vantage::test
