// weldPositions against the weld it replaced (kept here verbatim as the reference): the same
// welded vertices and the same map, bit for bit, on known answers, on adversarial clusters and
// on every shared model's primitives (those skip with a message when ../shared is absent).
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

using namespace vantage::engine;
namespace fs = std::filesystem;

namespace reference {
// The weld before the compact table and the recent-positions cache (main at a531ef3).
uint64_t mix(uint64_t x) {  // splitmix64's finaliser
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

uint64_t cellKey(int64_t x, int64_t y, int64_t z) {
    return mix(uint64_t(x) * 0x9E3779B97F4A7C15ull ^ mix(uint64_t(y) + 0x632BE59BD9B4E019ull) ^ mix(uint64_t(z) ^ 0x85EBCA77C2B2AE63ull));
}

/// Open-addressing map from cell key to the newest welded vertex of that cell. Written here
/// rather than std::unordered_map: one probe sequence in a flat array is several times faster
/// for the millions of lookups a large model needs.
class CellTable {
  public:
    explicit CellTable(size_t expected) {
        size_t n = 16;
        while (n < 2 * expected) n <<= 1;
        keys_.assign(n, 0);
        values_.assign(n, UINT32_MAX);
        mask_ = n - 1;
    }
    /// The slot of `key`: its value is UINT32_MAX when the key is absent.
    uint32_t& slot(uint64_t key) {
        key |= 1;  // 0 marks an empty slot
        for (size_t i = size_t(key) & mask_;; i = (i + 1) & mask_) {
            if (keys_[i] == key) return values_[i];
            if (keys_[i] == 0) {
                keys_[i] = key;
                return values_[i];
            }
        }
    }
    uint32_t find(uint64_t key) const {
        key |= 1;
        for (size_t i = size_t(key) & mask_;; i = (i + 1) & mask_) {
            if (keys_[i] == key) return values_[i];
            if (keys_[i] == 0) return UINT32_MAX;
        }
    }

  private:
    std::vector<uint64_t> keys_;
    std::vector<uint32_t> values_;
    size_t mask_;
};

std::vector<uint32_t> referenceWeld(const std::vector<Vec3f>& positions, float tolerance, std::vector<Vec3f>& welded) {
    welded.clear();
    std::vector<uint32_t> of(positions.size());
    // Cells eight times the tolerance: a match can only lie in a neighbour cell along an axis
    // where the point is within the tolerance of its cell's border, so a point probes about two
    // cells on average (larger cells chain more vertices in dense regions). Each cell chains its welded vertices through `next`; keys are hashed cell
    // coordinates (a collision only lengthens a chain: the distance test decides).
    const double tol = tolerance > 0 ? double(tolerance) : 0.0;
    const double cell = tol > 0 ? 8.0 * tol : 1.0;
    const double inv = 1.0 / cell;
    CellTable head(positions.size());
    std::vector<uint32_t> next;
    next.reserve(positions.size());
    for (size_t i = 0; i < positions.size(); ++i) {
        const Vec3f& p = positions[i];
        double c[3] = {std::floor(p.x * inv), std::floor(p.y * inv), std::floor(p.z * inv)};
        int lo[3], hi[3];
        for (int k = 0; k < 3; ++k) {
            double f = p[k] - c[k] * cell;  // position inside the cell, in [0, cell)
            lo[k] = tol > 0 && f <= tol ? -1 : 0;
            hi[k] = tol > 0 && f >= cell - tol ? 1 : 0;
        }
        uint32_t match = UINT32_MAX;
        for (int dx = lo[0]; dx <= hi[0]; ++dx)
            for (int dy = lo[1]; dy <= hi[1]; ++dy)
                for (int dz = lo[2]; dz <= hi[2]; ++dz) {
                    uint32_t first = head.find(cellKey(int64_t(c[0]) + dx, int64_t(c[1]) + dy, int64_t(c[2]) + dz));
                    for (uint32_t w = first; w != UINT32_MAX; w = next[w]) {
                        Vec3f d = welded[w] - p;
                        if (double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z <= tol * tol && w < match) match = w;
                    }
                }
        if (match == UINT32_MAX) {
            match = uint32_t(welded.size());
            welded.push_back(p);
            uint32_t& newest = head.slot(cellKey(int64_t(c[0]), int64_t(c[1]), int64_t(c[2])));
            next.push_back(newest);
            newest = match;
        }
        of[i] = match;
    }
    return of;
}
}  // namespace reference

namespace {

struct Welded {
    std::vector<uint32_t> of;
    std::vector<Vec3f> positions;
};

Welded weldNew(const std::vector<Vec3f>& p, float tol) {
    Welded w;
    w.of = weldPositions(p, tol, w.positions);
    return w;
}

Welded weldReference(const std::vector<Vec3f>& p, float tol) {
    Welded w;
    w.of = reference::referenceWeld(p, tol, w.positions);
    return w;
}

bool sameBits(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3f)) == 0);
}

void expectSameAsReference(const std::vector<Vec3f>& p, float tol, const std::string& what) {
    const Welded a = weldNew(p, tol), b = weldReference(p, tol);
    EXPECT_EQ(a.positions.size(), b.positions.size()) << what;
    EXPECT_TRUE(sameBits(a.positions, b.positions)) << what;
    EXPECT_TRUE(a.of == b.of) << what;
}

float diagonalOf(const std::vector<Vec3f>& p) {
    Bounds3f b;
    for (const auto& q : p)
        if (isFinite(q)) b.add(q);
    return length(b.diagonal());
}

fs::path modelsDir() {
    if (const char* env = std::getenv("VANTAGE_SHARED_MODELS")) return env;
    return fs::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models";
}

}  // namespace

TEST(Weld, KnownAnswersAtTheTolerance) {
    // Within the tolerance (inclusive) welds; not transitive; the earliest welded vertex wins.
    const std::vector<Vec3f> p{{0, 0, 0}, {0.5f, 0, 0}, {0.75f, 0, 0}, {1.25f, 0, 0}, {0, 0, 0}, {0.25f, 0, 0}};
    std::vector<Vec3f> welded;
    const auto of = weldPositions(p, 0.5f, welded);
    // 0.5 joins 0; 0.75 is 0.75 from 0: new; 1.25 is 0.5 from 0.75: joins it; 0.25 is within
    // the tolerance of both 0 and 0.75, and vertex 0 is the smaller index.
    EXPECT_EQ(of, (std::vector<uint32_t>{0, 0, 1, 1, 0, 0}));
    ASSERT_EQ(welded.size(), 2u);
    EXPECT_EQ(welded[1].x, 0.75f);
    // Order decides the representatives: reversed, 0.25 comes first and takes 0, 0.5 and 0.75.
    std::vector<Vec3f> r(p.rbegin(), p.rend());
    const auto ofr = weldPositions(r, 0.5f, welded);
    EXPECT_EQ(ofr, (std::vector<uint32_t>{0, 0, 1, 0, 0, 0}));
    EXPECT_EQ(welded[0].x, 0.25f);
    EXPECT_EQ(welded[1].x, 1.25f);
    // Tolerance 0: only equal positions (−0 equals 0).
    const auto of0 = weldPositions({{1, 2, 3}, {1, 2, 3.0000002f}, {-0.f, 0, 0}, {0, 0, 0}, {1, 2, 3}}, 0, welded);
    EXPECT_EQ(of0, (std::vector<uint32_t>{0, 1, 2, 2, 0}));
    for (const auto& q : {p, r}) expectSameAsReference(q, 0.5f, "known answers");
}

TEST(Weld, NonFinitePositionsWeldToNothing) {
    // As before (a NaN distance is never within the tolerance), each its own vertex; the
    // reference is not run here: it converted NaN cells to integers.
    const float nan = std::nanf(""), inf = INFINITY;
    std::vector<Vec3f> welded;
    const auto of = weldPositions({{nan, 0, 0}, {1, 1, 1}, {nan, 0, 0}, {1, 1, 1}, {inf, 0, 0}, {inf, 0, 0}}, 0.01f, welded);
    EXPECT_EQ(of, (std::vector<uint32_t>{0, 1, 2, 1, 3, 4}));
}

TEST(Weld, FarCoordinatesWeldWithoutOverflowingTheirCells) {
    // Cell coordinates past what an int64 holds (a float near its maximum at a small tolerance,
    // as fuzz_stl found): no undefined conversion (UBSan in scripts/test), and the same answer a
    // distance test gives: equal positions weld, distinct ones stay apart.
    const float big = 3e38f;
    for (float tol : {0.f, 1e-6f, 1e-3f}) {
        std::vector<Vec3f> welded;
        const auto of = weldPositions({{big, 0, 0}, {-big, big, 1}, {big, 0, 0}, {1, 1, 1}, {-big, big, 1}, {2.6e36f, -2.6e36f, 0}}, tol, welded);
        EXPECT_EQ(of, (std::vector<uint32_t>{0, 1, 0, 2, 1, 3})) << tol;
        EXPECT_EQ(welded.size(), 4u);
    }
}

TEST(Weld, AdversarialClustersMatchTheReference) {
    // Clusters whose points lie about one tolerance apart (chains, cell borders), exact
    // duplicates far apart in the order, negative coordinates, and a dense block of cells.
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1, 1);
    const float tol = 1e-3f;
    std::vector<Vec3f> p;
    for (int c = 0; c < 3000; ++c) {
        Vec3f centre{u(rng) * 0.5f, u(rng) * 0.5f, u(rng) * 0.5f};
        for (int k = 0; k < 6; ++k) p.push_back(centre + Vec3f{u(rng), u(rng), u(rng)} * (1.2f * tol));
    }
    for (int k = 0; k < 20000; ++k) p.push_back(p[size_t(rng()) % p.size()]);  // duplicates, any distance back
    for (int k = 0; k < 8000; ++k) p.push_back(Vec3f{float(k % 20), float(k / 20 % 20), float(k / 400)} * (0.9f * tol));
    std::shuffle(p.begin() + 18000, p.end(), rng);
    expectSameAsReference(p, tol, "clusters");
    expectSameAsReference(p, 0, "clusters, tolerance 0");
    expectSameAsReference(p, 8 * tol, "clusters, large tolerance");
    // The same bytes twice.
    const Welded a = weldNew(p, tol), b = weldNew(p, tol);
    EXPECT_TRUE(a.of == b.of && sameBits(a.positions, b.positions));
}

TEST(Weld, DistinctPositionsTakeTheIsolationSweepAndMatchTheReference) {
    // Positions that rarely repeat (a scan, a grid) are first swept for the isolated ones
    // (nothing within the 27 cells around): a 150 × 150 grid, with pairs and chains about one
    // tolerance apart across cell borders hidden in it, a few far duplicates (under 1 in 8, so
    // the sweep is taken), NaN and Inf, shuffled.
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1, 1);
    const float tol = 1e-3f;
    std::vector<Vec3f> p;
    for (int j = 0; j < 150; ++j)
        for (int i = 0; i < 150; ++i) p.push_back({0.05f * float(i) - 3, 0.05f * float(j), 0.01f * std::sin(float(i + j))});
    for (int c = 0; c < 400; ++c) {
        // A chain along a random direction, steps just under and just over the tolerance, from a
        // point on a cell border (cells are 8 tolerances wide).
        Vec3f at{8 * tol * float(int(u(rng) * 300)), u(rng), u(rng)}, step{u(rng), u(rng), u(rng)};
        step = step * (1 / length(step));
        for (int k = 0; k < 4; ++k) p.push_back(at), at = at + step * (tol * (k % 2 ? 1.02f : 0.98f));
    }
    for (int k = 0; k < 300; ++k) p.push_back(p[size_t(rng()) % p.size()]);
    p.push_back({NAN, 0, 0}), p.push_back({INFINITY, 1, 1});
    std::shuffle(p.begin(), p.end(), rng);
    std::vector<Vec3f> finite;
    for (const Vec3f& q : p)
        if (isFinite(q)) finite.push_back(q);
    for (float t : {tol, 0.f, 0.3f}) expectSameAsReference(finite, t, "distinct, tolerance " + std::to_string(t));
    // With the non-finite positions: each is its own vertex, and the rest weld as without them.
    const Welded with = weldNew(p, tol), without = weldNew(finite, tol);
    EXPECT_EQ(with.positions.size(), without.positions.size() + 2);
    const Welded a = weldNew(p, tol), b = weldNew(p, tol);
    EXPECT_TRUE(a.of == b.of && sameBits(a.positions, b.positions));
}

TEST(Weld, AnSTLStripMatchesTheReference) {
    // Unshared triangle corners, as a binary STL gives them: each vertex six times, far apart.
    std::vector<Vec3f> p;
    const int columns = 300, rows = 200;
    auto at = [](int i, int j) { return Vec3f{float(i), float(j), 0.1f * std::sin(float(i) * 0.05f) * std::cos(float(j) * 0.05f)}; };
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < columns; ++i) {
            for (Vec3f q : {at(i, j), at(i + 1, j), at(i + 1, j + 1)}) p.push_back(q);
            for (Vec3f q : {at(i, j), at(i + 1, j + 1), at(i, j + 1)}) p.push_back(q);
        }
    const Welded w = weldNew(p, 1e-6f * diagonalOf(p));
    EXPECT_EQ(w.positions.size(), size_t((columns + 1) * (rows + 1)));
    expectSameAsReference(p, 1e-6f * diagonalOf(p), "strip");
}

TEST(Weld, EverySharedModelsPrimitivesMatchTheReference) {
    const fs::path root = modelsDir();
    if (!fs::exists(root)) GTEST_SKIP() << "no shared models at " << root << " (../shared is absent)";
    size_t files = 0, primitives = 0;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
        std::string ext = e.path().extension().string();
        for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        // The formats that weld unshared corners (glTF is indexed already, and decoding its
        // textures would be most of this test's time).
        if (!e.is_regular_file() || (ext != ".stl" && ext != ".ply" && ext != ".off" && ext != ".3mf" && ext != ".obj")) continue;
        // The model alone (an OBJ with its .mtl files): positions need no textures.
        MemoryFileSet set;
        for (const auto& f : fs::directory_iterator(e.path().parent_path())) {
            const bool mtl = ext == ".obj" && f.path().extension() == ".mtl";
            if (!f.is_regular_file() || (f.path() != e.path() && !mtl)) continue;
            std::ifstream in(f.path(), std::ios::binary);
            set.add(f.path().filename().string(), std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), {}));
        }
        Scene s;
        try {
            s = loadScene(set, e.path().filename().string());
        } catch (const std::exception&) {
            continue;  // the must-fail files
        }
        ++files;
        for (const auto& mesh : s.meshes)
            for (const auto& prim : mesh.primitives) {
                ++primitives;
                const std::string what = fs::relative(e.path(), root).string();
                expectSameAsReference(prim.positions, 1e-6f * diagonalOf(prim.positions), what);
            }
    }
    EXPECT_GT(files, 80u);
    std::cout << "welded " << primitives << " primitives of " << files << " shared files both ways\n";
}
