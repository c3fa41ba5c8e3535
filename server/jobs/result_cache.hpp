// Values by content under a byte budget: least recently used entries leave first when it is
// exceeded. The result cache (keys: the SHA-256 of the model's files and the normalised options)
// and the texture cache (texture_cache.hpp) are the one LRU over two value types.
#pragma once

#include "vantage/engine/core/scene.hpp"

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

namespace vantage::server {

/// What an entry costs of the budget, besides its key.
inline size_t bytesOf(const std::string& s) { return s.size(); }
inline size_t bytesOf(const engine::Image& i) { return i.pixels.size() + i.name.size() + i.mimeType.size(); }

template <class Value>
class LruCache {
  public:
    explicit LruCache(size_t maxBytes) : maxBytes_(maxBytes) {}

    std::shared_ptr<const Value> get(const std::string& key) {
        std::lock_guard lock(mutex_);
        auto it = index_.find(key);
        if (it == index_.end()) return nullptr;
        order_.splice(order_.begin(), order_, it->second);
        return it->second->second;
    }

    void put(const std::string& key, std::shared_ptr<const Value> value) {
        if (!value || bytesOf(*value) + key.size() > maxBytes_) return;
        std::lock_guard lock(mutex_);
        if (auto it = index_.find(key); it != index_.end()) {
            bytes_ -= cost(*it->second);
            order_.erase(it->second);
            index_.erase(it);
        }
        order_.emplace_front(key, std::move(value));
        index_[key] = order_.begin();
        bytes_ += cost(order_.front());
        while (bytes_ > maxBytes_ && !order_.empty()) {
            bytes_ -= cost(order_.back());
            index_.erase(order_.back().first);
            order_.pop_back();
        }
    }

    size_t bytes() const {
        std::lock_guard lock(mutex_);
        return bytes_;
    }

    size_t entries() const {
        std::lock_guard lock(mutex_);
        return index_.size();
    }

  private:
    using Entry = std::pair<std::string, std::shared_ptr<const Value>>;
    static size_t cost(const Entry& e) { return e.first.size() + bytesOf(*e.second); }
    const size_t maxBytes_;
    mutable std::mutex mutex_;
    std::list<Entry> order_;  // most recent first
    std::unordered_map<std::string, typename std::list<Entry>::iterator> index_;
    size_t bytes_ = 0;
};

using ResultCache = LruCache<std::string>;

}  // namespace vantage::server
