// What the loaders share: running totals against the LoadLimits, and the default material.
#pragma once

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/limits.hpp"
#include "vantage/engine/core/scene.hpp"

#include <string>

namespace vantage::engine {

class SceneCounter {
  public:
    explicit SceneCounter(const LoadLimits& limits) : limits_(limits) {}

    void addVertices(size_t n, const std::string& what) { add(vertices_, n, limits_.maxVertices, "vertices", what); }
    void addStoredTriangles(size_t n, const std::string& what) {
        add(storedTriangles_, n, limits_.maxTriangles, "triangles", what);
    }
    void addWorldTriangles(size_t n, const std::string& what) {
        add(worldTriangles_, n, limits_.maxTriangles, "triangles in the world (instances expanded)", what);
    }
    /// The most indices one index accessor may hold: enough for every triangle still allowed.
    size_t indexBudget() const { return 3 * (limits_.maxTriangles - storedTriangles_) + 2; }

  private:
    static void add(size_t& total, size_t n, size_t limit, const char* noun, const std::string& what) {
        if (n > limit || total > limit - n)
            throw Error(ErrorCode::TooLarge, what + ": more " + noun + " than the limit of " + std::to_string(limit));
        total += n;
    }

    const LoadLimits& limits_;
    size_t vertices_ = 0, storedTriangles_ = 0, worldTriangles_ = 0;
};

/// The material of primitives that name none, added to the scene the first time it is needed.
class DefaultMaterial {
  public:
    explicit DefaultMaterial(Material prototype) : prototype_(std::move(prototype)) {}
    int index(Scene& scene) {
        if (index_ < 0) {
            index_ = int(scene.materials.size());
            scene.materials.push_back(prototype_);
        }
        return index_;
    }

  private:
    Material prototype_;
    int index_ = -1;
};

}  // namespace vantage::engine
