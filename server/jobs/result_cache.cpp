#include "result_cache.hpp"

namespace vantage::server {

std::shared_ptr<const std::string> ResultCache::get(const std::string& key) {
    std::lock_guard lock(mutex_);
    auto it = index_.find(key);
    if (it == index_.end()) return nullptr;
    order_.splice(order_.begin(), order_, it->second);
    return it->second->second;
}

void ResultCache::put(const std::string& key, std::shared_ptr<const std::string> value) {
    if (!value || value->size() + key.size() > maxBytes_) return;
    std::lock_guard lock(mutex_);
    if (auto it = index_.find(key); it != index_.end()) {
        bytes_ -= it->second->first.size() + it->second->second->size();
        order_.erase(it->second);
        index_.erase(it);
    }
    order_.emplace_front(key, std::move(value));
    index_[key] = order_.begin();
    bytes_ += key.size() + order_.front().second->size();
    while (bytes_ > maxBytes_ && !order_.empty()) {
        bytes_ -= order_.back().first.size() + order_.back().second->size();
        index_.erase(order_.back().first);
        order_.pop_back();
    }
}

size_t ResultCache::bytes() const {
    std::lock_guard lock(mutex_);
    return bytes_;
}

size_t ResultCache::entries() const {
    std::lock_guard lock(mutex_);
    return index_.size();
}

}  // namespace vantage::server
