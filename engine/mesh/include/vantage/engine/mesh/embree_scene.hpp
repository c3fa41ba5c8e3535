// One Embree device and a static scene of one triangle mesh: what the closest-point queries
// (SurfaceLocator) and the visibility rays (Occluder) both build.
#pragma once

#include "vantage/engine/mesh/mesh.hpp"

#include <embree3/rtcore.h>

namespace vantage::engine {

struct EmbreeScene {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;  // null for a mesh without triangles

    explicit EmbreeScene(const TriangleMesh&);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;
};

}  // namespace vantage::engine
