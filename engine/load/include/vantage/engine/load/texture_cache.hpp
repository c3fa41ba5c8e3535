// Decoded textures kept between loads: the loader asks before it decodes an image and hands over
// what it decoded. The engine holds no state between requests; the service owns one (by the
// SHA-256 of the encoded bytes, server/jobs/texture_cache.hpp).
#pragma once

#include "vantage/engine/core/scene.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <span>

namespace vantage::engine {

class TextureCache {
  public:
    virtual ~TextureCache() = default;
    /// The image `encoded` decodes to at `reduction` (decodeImage's): a kept copy, or what
    /// decode() gives (kept when it succeeds). Called from several threads at once.
    virtual std::optional<Image> get(std::span<const uint8_t> encoded, int reduction,
                                     const std::function<std::optional<Image>()>& decode) = 0;
};

}  // namespace vantage::engine
