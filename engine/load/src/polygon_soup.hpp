// What the single-mesh readers (STL, PLY, OFF) parse into before it becomes a Scene: vertices
// with optional normals and colours, and faces of any arity as index lists.
#pragma once

#include "scene_limits.hpp"

#include "vantage/engine/core/scene.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace vantage::engine {

struct PolygonSoup {
    std::vector<Vec3f> positions;   // #V
    std::vector<Vec3f> normals;     // #V or empty
    std::vector<Vec4f> colors;      // #V or empty; linear RGBA
    std::vector<uint32_t> corners;  // every face's vertex indices, face after face
    std::vector<uint32_t> faceEnd;  // #F: end of each face in corners
    std::vector<Vec4f> faceColors;  // #F or empty; linear RGBA (OFF per-face colours)
};

/// The light grey, two-sided dielectric of a model that names no material (white when vertex
/// colours carry the colour, which multiplies it).
Material plainMaterial(bool vertexColors);

/// Turns a soup into one mesh placed once. Faces of more than three corners go through
/// triangulatePolygon; faces of fewer, or naming a vertex out of range, are errors naming the
/// face. Vertices no face uses are dropped (with a warning); a soup without faces is a point
/// cloud (pointCloudScene). Per-face colours become vertex colours where each
/// vertex's faces agree; otherwise every face gets vertices of its own.
/// `what` prefixes messages ("PLY", "OFF"). Triangle counts are checked against the limits as
/// they grow.
/// A soup's vertices as one point set placed once, with their colours (normals are not used:
/// points are drawn as spheres). No vertices: an empty scene.
Scene pointCloudScene(PolygonSoup&& soup, ModelFormat format, const std::string& what);

Scene sceneFromSoup(PolygonSoup&& soup, ModelFormat format, const std::string& what, const LoadLimits& limits);

}  // namespace vantage::engine
