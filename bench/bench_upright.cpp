// The up estimate under rotation (UPRIGHT.md's protocol): every OBJ of the judged set
// (../shared/bench/views12-shared.json) turned by the 24 axis-aligned rotations and by 20
// random ones, each read as an OBJ is (+Y convention, the geometry may overturn it); prints the
// share within 10° of the judged up, the failures with their confidence, and whether an
// unrotated file was flipped away from its correct convention.
//   bench_upright [VIEWS12_JSON] [MODELS_DIR]
#include "shared_models.hpp"
#include "upright_trials.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace fs = std::filesystem;
using namespace vantage;
using engine::Vec3f;

namespace {

Vec3f axisOf(const std::string& name) {
    const float sign = name[0] == '-' ? -1.f : 1.f;
    const char a = name.back();
    return a == 'x' ? Vec3f{sign, 0, 0} : a == 'y' ? Vec3f{0, sign, 0} : Vec3f{0, 0, sign};
}

float degreesBetween(Vec3f a, Vec3f b) {
    return std::acos(std::clamp(engine::dot(a, b) / (engine::length(a) * engine::length(b)), -1.f, 1.f)) * 180 / 3.14159265f;
}

}  // namespace

int main(int argc, char** argv) {
    const fs::path truthPath = argc > 1 ? fs::path(argv[1]) : bench::sharedModels() / ".." / "bench" / "views12-shared.json";
    const fs::path root = argc > 2 ? fs::path(argv[2]) : bench::sharedModels();
    const std::string only = argc > 3 ? argv[3] : "";  // only the models whose path contains this
    std::ifstream in(truthPath);
    if (!in) {
        std::printf("bench_upright: no %s (../shared absent?)\n", truthPath.c_str());
        return 0;
    }
    const nlohmann::json truth = nlohmann::json::parse(in)["models"];
    // VANTAGE_UPRIGHT_DUMP=FILE: one JSON line per estimate with every candidate's evidence.
    const char* dumpPath = std::getenv("VANTAGE_UPRIGHT_DUMP");
    std::ofstream dump;
    if (dumpPath) dump.open(dumpPath);
    std::printf("machine: %s\n", bench::machine().c_str());
    const auto axisTurns = test::axisAlignedRotations();
    int axisRight = 0, axisTotal = 0, randomRight = 0, randomTotal = 0, flippedAsIs = 0;
    double ms = 0;
    // Every estimate's confidence and whether the best candidate was right, for the threshold.
    const double edges[] = {0, 0.1, 0.2, 0.3, 0.5, 1.01};
    int bucketRight[5] = {}, bucketWrong[5] = {};
    // The same decisions at other confidence thresholds, recomputed from the candidates.
    const float thresholds[] = {0.1f, 0.15f, 0.2f, 0.25f, 0.3f, 0.4f};
    int atAxis[6] = {}, atRandom[6] = {}, atFlips[6] = {};
    for (const auto& [rel, g] : truth.items()) {
        if (fs::path(rel).extension() != ".obj" || rel.find(only) == std::string::npos) continue;
        const Vec3f up = axisOf(g["up"].get<std::string>());
        engine::Surface s = bench::loadSurface(root / rel);
        engine::RoiResult roi = engine::computeRoi(s);
        uint64_t seed = 1;
        int right[2] = {0, 0}, total[2] = {0, 0};
        // A flip counts only where the file's own up (+Y, unrotated) was right: a Z-up file's
        // convention is wrong to begin with.
        const bool conventionRight = degreesBetween(Vec3f{0, 1, 0}, up) <= 10;
        for (int k = 0; k < 44; ++k) {
            const bool axis = k < 24;
            const test::Rotation r = axis ? axisTurns[size_t(k)] : test::randomRotation(seed);
            const auto t0 = std::chrono::steady_clock::now();
            engine::ViewResult v = test::viewsTurned(s, roi, r);
            ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
            const float error = degreesBetween(v.up, up);
            if (dump) {  // every candidate's evidence in the model's frame, for studying rules offline
                nlohmann::json cs = nlohmann::json::array();
                for (const auto& c : v.upEstimate.candidates) {
                    const Vec3f u = r.applyTransposed(c.up);
                    cs.push_back({{"up", {u.x, u.y, u.z}}, {"margin", c.margin}, {"standing_margin", c.standingMargin},
                                  {"rocks", c.rocks}, {"tilt_deg", c.tiltDeg}, {"topples", c.topples}, {"symmetric", c.symmetric},
                                  {"cut", c.cut}, {"on_rim", c.onRim}, {"feet", c.feet}, {"on_feet", c.onFeet}, {"band", c.band},
                                  {"height", c.height}, {"score", c.score}, {"valid", c.valid()}});
                }
                const Vec3f conv = r.applyTransposed({0, 1, 0});
                dump << nlohmann::json{{"model", rel}, {"trial", k}, {"truth", {up.x, up.y, up.z}},
                                       {"convention", {conv.x, conv.y, conv.z}}, {"axis_aligned", v.upEstimate.axisAligned},
                                       {"confidence", v.upEstimate.confidence}, {"chosen", {v.up.x, v.up.y, v.up.z}},
                                       {"candidates", cs}}.dump()
                     << "\n";
            }
            if (!v.upEstimate.candidates.empty()) {
                const engine::UpCandidate& best = v.upEstimate.candidates[0];
                const Vec3f convention = r.applyTransposed({0, 1, 0});
                for (int t = 0; t < 6; ++t) {
                    engine::UprightOptions at;
                    at.minConfidence = float(thresholds[t]);
                    const bool overturn =
                        engine::overturnsConvention(v.upEstimate.candidates, {0, 1, 0}, v.upEstimate.confidence, at);
                    const bool right = degreesBetween(overturn ? r.applyTransposed(best.up) : convention, up) <= 10;
                    (axis ? atAxis : atRandom)[t] += right;
                    if (k == 0 && !right && conventionRight) ++atFlips[t];
                }
                const bool bestRight = degreesBetween(r.applyTransposed(best.up), up) <= 10;
                for (int b = 0; b < 5; ++b)
                    if (v.upEstimate.confidence >= edges[b] && v.upEstimate.confidence < edges[b + 1])
                        (bestRight ? bucketRight : bucketWrong)[b]++;
            }
            const bool ok = error <= 10;
            right[axis ? 0 : 1] += ok, total[axis ? 0 : 1] += 1;
            if (k == 0 && !ok && conventionRight) ++flippedAsIs;
            if (!ok) {
                float conventionMargin = NAN;  // the file's +Y, as a candidate
                for (const auto& c : v.upEstimate.candidates)
                    if (c.up.y > 0.9999f) conventionMargin = c.margin;
                std::printf("  %-48s %s %2d: off by %5.1f°, %s, confidence %.2f, runner-up %s, convention's margin %.2f\n",
                            rel.c_str(), axis ? "axis" : "random", axis ? k : k - 24, error,
                            engine::upSourceName(v.upEstimate.source), v.upEstimate.confidence,
                            degreesBetween(v.upEstimate.runnerUp, up) <= 10 ? "right" : "wrong", conventionMargin);
            }
        }
        std::printf("%-50s axis-aligned %2d/%d  random %2d/%d\n", rel.c_str(), right[0], total[0], right[1], total[1]);
        axisRight += right[0], axisTotal += total[0], randomRight += right[1], randomTotal += total[1];
    }
    std::printf("the best candidate by confidence (right/wrong):");
    for (int b = 0; b < 5; ++b) std::printf(" [%.1f, %.1f) %d/%d", edges[b], std::min(edges[b + 1], 1.0), bucketRight[b], bucketWrong[b]);
    std::printf("\n");
    for (int t = 0; t < 6; ++t)
        std::printf("at confidence >= %.2f: axis-aligned %d/%d, random %d/%d, unrotated flipped %d\n", thresholds[t], atAxis[t],
                    axisTotal, atRandom[t], randomTotal, atFlips[t]);
    std::printf("within 10° of the judged up: axis-aligned %d/%d = %.1f %%, random %d/%d = %.1f %%; "
                "unrotated files flipped away from a correct convention: %d; %.0f ms per estimate (selectViews)\n",
                axisRight, axisTotal, 100.0 * axisRight / std::max(axisTotal, 1), randomRight, randomTotal,
                100.0 * randomRight / std::max(randomTotal, 1), flippedAsIs, ms / std::max(axisTotal + randomTotal, 1));
    return 0;
}
