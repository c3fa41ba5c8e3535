// The two mesh-compression extensions: KHR_draco_mesh_compression (Debian's libdraco) and
// EXT_meshopt_compression (meshoptimizer's decoders).
#pragma once

#include "scene_limits.hpp"

#include "vantage/engine/load/limits.hpp"
#include "vantage/engine/core/scene.hpp"

#include <tiny_gltf.h>

#include <optional>
#include <string>
#include <string_view>

namespace vantage::engine::gltf {

/// tinygltf 2.7 refuses two valid constructs of compressed files: the data-less fallback buffers
/// of EXT_meshopt_compression, and index accessors without a buffer view on Draco primitives.
/// Returns the JSON with each fallback buffer given a one-byte data URI (its views are decoded
/// instead) and the Draco primitives' "indices" dropped (their faces come from Draco), or
/// nullopt when there is nothing to change.
std::optional<std::string> patchJsonForTinygltf(std::string_view json);

/// Decodes every EXT_meshopt_compression buffer view into a buffer of its own and points the
/// view at it, so that accessors read decoded bytes through the usual checks.
void decodeMeshoptViews(tinygltf::Model&, const LoadLimits&);

/// The geometry of a KHR_draco_mesh_compression primitive (attributes and triangles; the
/// caller sets the material).
Primitive decodeDracoPrimitive(const tinygltf::Model&, const tinygltf::Primitive&, const tinygltf::Value& extension,
                               SceneCounter&, const std::string& what);

}  // namespace vantage::engine::gltf
