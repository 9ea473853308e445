// Answers of the review renders (turntables), kept by what made them: the document, its version
// and every parameter. A document's version changes with every op, so an entry never goes stale;
// the least recently used go first once the bytes pass the budget.
#pragma once

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>

namespace glint::server {

class RenderCache {
 public:
  explicit RenderCache(std::size_t maxBytes) : maxBytes_(maxBytes) {}

  /// The answer kept for `key`, or null.
  std::shared_ptr<const std::string> find(const std::string& key) {
    std::lock_guard lock(mutex_);
    const auto it = index_.find(key);
    if (it == index_.end()) return nullptr;
    order_.splice(order_.begin(), order_, it->second);  // now the most recently used
    return it->second->second;
  }

  /// Keeps `value` under `key` (an answer larger than the whole budget is not kept).
  void put(const std::string& key, std::shared_ptr<const std::string> value) {
    std::lock_guard lock(mutex_);
    if (!value || value->size() > maxBytes_) return;
    if (const auto it = index_.find(key); it != index_.end()) {
      bytes_ -= it->second->second->size();
      order_.erase(it->second);
      index_.erase(it);
    }
    bytes_ += value->size();
    order_.emplace_front(key, std::move(value));
    index_[key] = order_.begin();
    while (bytes_ > maxBytes_) {
      bytes_ -= order_.back().second->size();
      index_.erase(order_.back().first);
      order_.pop_back();
    }
  }

  std::size_t bytes() const {
    std::lock_guard lock(mutex_);
    return bytes_;
  }

 private:
  using Entry = std::pair<std::string, std::shared_ptr<const std::string>>;
  mutable std::mutex mutex_;
  std::list<Entry> order_;  // most recently used first
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
  std::size_t bytes_ = 0;
  const std::size_t maxBytes_;
};

}  // namespace glint::server
