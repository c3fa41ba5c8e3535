// The local spacing of a point cloud: the median k-th-nearest-neighbour distance, over a stride
// of the points, found in a uniform grid (written here: the engine has no k-d tree library, and
// a sorted array of packed cell keys is small, exact and deterministic).
#include "vantage/engine/mesh/point_spacing.hpp"

#include "vantage/engine/mesh/prepare.hpp"

#include "radix_sort.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>

namespace vantage::engine {
namespace {

/// The k smallest squared distances seen so far, ascending.
class Nearest {
  public:
    explicit Nearest(size_t k) : k_(k) {}
    void offer(double d2) {
        if (best_.size() == k_ && d2 >= best_.back()) return;
        best_.insert(std::upper_bound(best_.begin(), best_.end(), d2), d2);
        if (best_.size() > k_) best_.pop_back();
    }
    bool full() const { return best_.size() == k_; }
    bool empty() const { return best_.empty(); }
    double last() const { return best_.back(); }
    void clear() { best_.clear(); }

  private:
    size_t k_;
    std::vector<double> best_;
};

double distance2(Vec3f a, Vec3f b) {
    const double x = double(a.x) - b.x, y = double(a.y) - b.y, z = double(a.z) - b.z;
    return x * x + y * y + z * z;
}

float median(std::vector<float> values) {
    if (values.empty()) return 0;
    auto mid = values.begin() + std::ptrdiff_t(values.size() / 2);
    std::nth_element(values.begin(), mid, values.end());
    return *mid;
}

/// Points sorted by their cell; a cell's points are one run of equal keys, in index order.
class CellGrid {
  public:
    static constexpr int64_t kAxis = (int64_t(1) << 21) - 1;  // cells per axis that pack into 63 bits

    CellGrid(const std::vector<Vec3f>& points, Vec3f origin, double cell) : origin_(origin), inv_(1 / cell) {
        // Keys pack each axis in the bits its largest cell needs, so that the radix sort has
        // few passes; their order is (x, y, z)'s, as it was with 21 bits an axis.
        std::array<int64_t, 3> top{};
        for (const Vec3f& p : points) {
            const auto c = cellOf(p);
            for (size_t k = 0; k < 3; ++k) top[k] = std::max(top[k], c[k]);
        }
        for (size_t k = 0; k < 3; ++k) top_[k] = top[k], bits_[k] = bitsFor(uint64_t(top[k]));
        entries_.reserve(points.size());
        for (size_t i = 0; i < points.size(); ++i) {
            const auto c = cellOf(points[i]);
            entries_.emplace_back(key(c[0], c[1], c[2]), uint32_t(i));
        }
        // Stable by key: the entries were made in index order, so this is their (key, index) order.
        radixSort(entries_, 0, bits_[0] + bits_[1] + bits_[2], [](const auto& e) { return e.first; });
    }
    std::array<int64_t, 3> cellOf(Vec3f p) const {
        return {axis(p.x - origin_.x), axis(p.y - origin_.y), axis(p.z - origin_.z)};
    }
    /// Calls f(index) for every point of cell (x, y, z); returns how many.
    template <class F>
    size_t visit(int64_t x, int64_t y, int64_t z, const F& f) const {
        if (x < 0 || y < 0 || z < 0 || x > top_[0] || y > top_[1] || z > top_[2]) return 0;  // no point there
        const uint64_t k = key(x, y, z);
        auto it = std::lower_bound(entries_.begin(), entries_.end(), std::pair<uint64_t, uint32_t>{k, 0});
        size_t n = 0;
        for (; it != entries_.end() && it->first == k; ++it, ++n) f(it->second);
        return n;
    }

  private:
    int64_t axis(float offset) const {
        const double c = std::floor(double(offset) * inv_);
        return c <= 0 ? 0 : c >= double(kAxis) ? kAxis : int64_t(c);
    }
    uint64_t key(int64_t x, int64_t y, int64_t z) const {
        return uint64_t(x) << (bits_[1] + bits_[2]) | uint64_t(y) << bits_[2] | uint64_t(z);
    }

    Vec3f origin_;
    double inv_;
    std::array<int64_t, 3> top_{};  // the largest cell coordinate of any point, per axis
    std::array<int, 3> bits_{};
    std::vector<std::pair<uint64_t, uint32_t>> entries_;
};

/// The k-th distance of the sample `q` from the rings of cells around it, or -1 when it has
/// not found k neighbours within `maxRings` (isolated at this cell size). `work` counts the
/// points looked at.
double ringSearch(const CellGrid& grid, const std::vector<Vec3f>& points, uint32_t q, double cell, int maxRings,
                  Nearest& nearest, size_t& work) {
    nearest.clear();
    const Vec3f p = points[q];
    const auto c = grid.cellOf(p);
    for (int r = 0; r <= maxRings; ++r) {
        // The shell of cells at Chebyshev distance r.
        for (int64_t dx = -r; dx <= r; ++dx)
            for (int64_t dy = -r; dy <= r; ++dy)
                for (int64_t dz = -r; dz <= r; ++dz) {
                    if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;
                    work += 1 + grid.visit(c[0] + dx, c[1] + dy, c[2] + dz, [&](uint32_t j) {
                        if (j != q) nearest.offer(distance2(p, points[j]));
                    });
                }
        // Points not yet seen lie at least r cells away.
        const double reach = double(r) * cell;
        if (nearest.full() && nearest.last() <= reach * reach) return std::sqrt(nearest.last());
    }
    return -1;
}

/// The finite points' box and its diagonal (in double).
struct Extent {
    Bounds3f box;
    double diagonal = 0;  // 0 when there are not two distinct finite places, or it overflows
    bool allFinite = true;
};

Extent extentOf(const std::vector<Vec3f>& input) {
    Extent e;
    // std::min and max, inlined, rather than Bounds3f::add's calls to fmin and fmax: the points
    // are finite here, where they agree (up to the sign of a zero, which moves no cell).
    Vec3f lo = e.box.min, hi = e.box.max;
    for (const Vec3f& p : input)
        if (isFinite(p)) {
            lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
            hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
        } else {
            e.allFinite = false;
        }
    e.box.min = lo, e.box.max = hi;
    if (e.box.empty()) return e;
    const Vec3f d = e.box.diagonal();
    const double diagonal = std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z);
    e.diagonal = diagonal > 0 && std::isfinite(diagonal) ? diagonal : 0;
    return e;
}

float weldToleranceOf(const Extent& e) { return float(1e-6 * e.diagonal); }

/// The finite points welded at the spacing's tolerance: points at the same place are one point
/// (a scan's duplicates would give distance 0).
std::vector<Vec3f> weldFinite(const std::vector<Vec3f>& input, const Extent& extent) {
    std::vector<Vec3f> finite, welded;
    finite.reserve(input.size());
    for (const Vec3f& p : input)
        if (isFinite(p)) finite.push_back(p);
    weldPositions(finite, weldToleranceOf(extent), welded);
    return welded;
}

/// The spacing of points welded already, with the extent of the points before welding.
float spacingOfWelded(const std::vector<Vec3f>& points, const Extent& extent, const PointSpacingOptions& o) {
    const Bounds3f& box = extent.box;
    const double diagonal = extent.diagonal;
    const size_t n = points.size();
    if (n < 2) return 0;
    const size_t k = std::min(size_t(std::max(1, o.neighbours)), n - 1);
    const size_t samples = std::max<size_t>(1, o.maxSamples);
    const size_t stride = (n + samples - 1) / samples;
    Nearest nearest(k);
    std::vector<float> measured;

    if (n <= 2048) {  // small: every pair, exactly
        for (size_t i = 0; i < n; i += stride) {
            nearest.clear();
            for (size_t j = 0; j < n; ++j)
                if (j != i) nearest.offer(distance2(points[i], points[j]));
            measured.push_back(float(std::sqrt(nearest.last())));
        }
        return median(std::move(measured));
    }
    // Bounded work whatever the distribution: past the budget, the samples measured so far decide.
    const size_t budget = 256 * n + (size_t(1) << 20);
    double cell = 2 * diagonal / std::sqrt(double(n));
    for (int attempt = 0; attempt < 6; ++attempt, cell *= 4) {
        const CellGrid grid(points, box.min, cell);
        measured.clear();
        size_t tried = 0, work = 0;
        for (size_t i = 0; i < n && work < budget; i += stride, ++tried) {
            const double dk = ringSearch(grid, points, uint32_t(i), cell, o.maxRings, nearest, work);
            if (dk >= 0) measured.push_back(float(dk));
        }
        if (2 * measured.size() >= tried) return median(std::move(measured));
    }
    return median(std::move(measured));
}


}  // namespace

float pointSpacing(const std::vector<Vec3f>& input, const PointSpacingOptions& o) {
    const Extent extent = extentOf(input);
    return extent.diagonal == 0 ? 0 : spacingOfWelded(weldFinite(input, extent), extent, o);
}

float pointSpacing(const std::vector<Vec3f>& input, const std::vector<Vec3f>& welded, float weldedAt,
                   const PointSpacingOptions& o) {
    const Extent extent = extentOf(input);
    if (extent.diagonal == 0) return 0;
    return extent.allFinite && weldedAt == weldToleranceOf(extent) ? spacingOfWelded(welded, extent, o)
                                               : spacingOfWelded(weldFinite(input, extent), extent, o);
}

}  // namespace vantage::engine
