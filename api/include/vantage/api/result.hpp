// The result of a thumbnail request and its JSON (DESIGN.md): the model's facts, the views in
// rank order with their images as base64, covered interest and timings per stage.
#pragma once

#include "vantage/engine/core/math.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace vantage::api {

struct EncodedImage {
    std::string mime;
    int width = 0, height = 0;
    std::vector<uint8_t> bytes;
};

struct ViewImage {
    int rank = 0;
    engine::Vec3f direction;
    float azimuthDeg = 0, elevationDeg = 0, interestGain = 0;
    EncodedImage image;
};

/// One uploaded file: its name, size and own SHA-256 (hex).
struct FileDigest {
    std::string name;
    size_t bytes = 0;
    std::string sha256;
};

struct ThumbnailResult {
    std::string sha256, format;  // sha256: the digest of the upload set (names, sizes, bytes): the cache key's part and the ETag's
    std::vector<FileDigest> files;  // each file of the upload with its own digest
    size_t vertices = 0, triangles = 0, components = 0;
    std::vector<ViewImage> views;
    float coveredInterest = 0;
    engine::Vec3f up{0, 1, 0};  // the up the views were chosen with
    struct UpEstimate {
        std::string source = "format";  // format, estimated or request
        float confidence = 0;
        engine::Vec3f runnerUp{0, 1, 0};
    } upEstimate;
    std::optional<EncodedImage> heatmap;
    std::vector<std::string> warnings;  // what the loader repaired or ignored, and stages skipped (a point cloud's regions of interest)
    std::vector<std::pair<std::string, double>> timingsMs;  // load, prepare, roi, views, render, encode, total
    uint64_t raysTraced = 0;  // for metrics; not in the JSON
};

std::string resultJson(const ThumbnailResult&);

/// Standard base64 (OpenSSL's encoder).
std::string base64(const std::vector<uint8_t>&);

}  // namespace vantage::api
