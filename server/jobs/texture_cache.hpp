// The service's decoded textures between requests (cache.texture_bytes): by the SHA-256 of the
// encoded bytes and the reduction, in the LRU the result cache uses, with its hit and miss counts.
#pragma once

#include "result_cache.hpp"

#include "vantage/engine/load/texture_cache.hpp"

#include <atomic>

namespace vantage::server {

class ServiceTextureCache : public engine::TextureCache {
  public:
    explicit ServiceTextureCache(size_t maxBytes) : lru_(maxBytes) {}
    std::optional<engine::Image> get(std::span<const uint8_t> encoded, int reduction,
                                     const std::function<std::optional<engine::Image>()>& decode) override;
    uint64_t hits() const { return hits_.load(); }
    uint64_t misses() const { return misses_.load(); }
    size_t bytes() const { return lru_.bytes(); }
    size_t entries() const { return lru_.entries(); }

  private:
    LruCache<engine::Image> lru_;
    std::atomic<uint64_t> hits_{0}, misses_{0};
};

}  // namespace vantage::server
