// The options of a thumbnail request (query parameters of DESIGN.md), validated here so that a
// bad value is a 400 naming the parameter before any work starts.
#pragma once

#include "vantage/engine/core/math.hpp"
#include "vantage/render/image_format.hpp"

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vantage::api {

/// A request option that cannot be used; the message names it.
class BadOption : public std::invalid_argument {
  public:
    BadOption(const std::string& parameter, const std::string& why)
        : std::invalid_argument("parameter '" + parameter + "': " + why), parameter_(parameter) {}
    const std::string& parameter() const { return parameter_; }

  private:
    std::string parameter_;
};

struct ThumbnailOptions {
    int width = 256, height = 256;
    int maxViews = 4;
    int samplesPerPixel = 10;  // the first pass; edges get more (render::RenderOptions::silhouetteSampleFactor)
    render::ImageFormat format = render::ImageFormat::Png;
    bool transparent = true;
    engine::Vec3f background{1, 1, 1};  // linear RGB, when not transparent
    bool heatmap = false;
    float minElevationDeg = -10;
    std::string up = "auto";  // "auto" (the format's convention, overturned when confident) or x, -x, y, -y, z, -z
};

/// The bounds a deployment allows (from its config).
struct OptionLimits {
    int maxSize = 2048;
    int maxSamplesPerPixel = 1024;
    int maxViews = 8;
};

using QueryParams = std::vector<std::pair<std::string, std::string>>;

/// Options from query parameters: size, width, height, views, spp, format, background
/// ("transparent" or a hex colour RRGGBB / #RRGGBB), heatmap (true/false/1/0),
/// min_elevation, up (auto, x, -x, y, -y, z, -z; "+x" too). Unknown or repeated parameters and bad values throw BadOption.
ThumbnailOptions parseOptions(const QueryParams&, const ThumbnailOptions& defaults = {}, const OptionLimits& = {});

/// A canonical text of the options: equal options give equal text (the cache key's part).
std::string normalizedOptions(const ThumbnailOptions&);

/// A query string that parseOptions reads back as `o` (for a worker on another replica).
std::string optionsQuery(const ThumbnailOptions& o);

/// Splits a raw query string ("a=1&b=x%20y") into decoded pairs; '+' is a space.
QueryParams parseQueryString(std::string_view);

}  // namespace vantage::api
