// How many placements a 3MF's build expands to, counted from the model parts' XML before lib3mf
// reads them: lib3mf 1.8.1 walks every path through shared components while reading
// (CModelComponentsObject::isValidForSlices), so components doubling at each of 40 levels hang
// it. Counting is linear in the objects (each object's count is memoised).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace vantage::engine {

/// `parts`: (zip entry name, inflated XML) of every .model part. Throws TooLarge when the build
/// items expand, through components, to more than `maxPlacements` mesh placements or component
/// visits, and InvalidInput when components form a cycle. References to objects it cannot find
/// count as one placement (lib3mf reports them).
void checkComponentExpansion(const std::vector<std::pair<std::string, std::string>>& parts, uint64_t maxPlacements,
                             size_t maxDepth);

}  // namespace vantage::engine
