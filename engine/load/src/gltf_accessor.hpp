// Reading glTF accessors with every offset, stride, count and index checked against the
// buffers actually present, so that no input can make a read leave the uploaded bytes.
#pragma once

#include <tiny_gltf.h>

#include <cstdint>
#include <string>
#include <vector>

namespace vantage::engine::gltf {

/// Elements of a float-valued accessor (float, or normalised integers as
/// KHR_mesh_quantization allows) as #count × nComponents floats. `allowed` lists the
/// accepted TINYGLTF_TYPE_* values; `maxCount` bounds the allocation.
std::vector<float> readFloats(const tinygltf::Model&, int accessor, std::initializer_list<int> allowedTypes,
                              size_t maxCount, const std::string& what);

/// Integer elements (unsigned byte/short/int, unnormalised) as uint32, #count × nComponents.
std::vector<uint32_t> readUints(const tinygltf::Model&, int accessor, std::initializer_list<int> allowedTypes,
                                size_t maxCount, const std::string& what);

/// Number of elements an accessor declares, after checking the index.
size_t accessorCount(const tinygltf::Model&, int accessor, const std::string& what);

/// Components of an accessor's type (SCALAR 1 … MAT4 16).
int componentsOf(const tinygltf::Model&, int accessor);

}  // namespace vantage::engine::gltf
