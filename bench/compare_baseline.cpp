// The whole request against a baseline build, side by side in one run (issue 21): both
// `vantage` binaries thumbnail the same models at the same sizes, in alternating rounds, and
// this prints per model and size each build's stage timings (the result's timings_ms and the
// process's wall time), their ratios, the view count and the time per view, and the quality
// of each build's images against the baseline's 1024-spp render of the same view (display-space
// RMSE and SSIM; bench/image_quality.hpp).
//
// compare_baseline --baseline BIN [--candidate BIN] [--rounds N] [--sizes 256,512] [--views N]
//                  [--reference-spp N] [--cache DIR] [--images DIR] [--candidate-args "ARGS"] [--straight-candidate]
//                  [--reuse-baseline] [--quick] [MODEL_NAME...]
//
// The candidate renders the baseline's camera directions (`thumbnail --directions`, taken from
// the baseline's first result), so a build that chose fewer views would gain nothing; it still
// selects its own (timed). Each round runs the baseline, then the candidate; ratios are taken
// within a round (the shared machine drifts) and their medians printed. The references are
// `BASELINE render MODEL --dir D --size S --spp 1024` (no denoiser above 256 spp), cached in
// DIR by the baseline binary's size and time, the model, the direction, the size and the spp.
// --reuse-baseline: the baseline's run kept in --images is measured again instead of being run
// (to try candidate settings in turn; its times are that run's, not this one's).
// --quick: Duck at 256² in one round. --candidate-args: extra options for the candidate's
// `thumbnail` (to try a setting: "--spp 8").
// The baseline (0693841, before a94c368) wrote PNGs whose partly covered pixels OpenImageIO
// divided by alpha a second time (it takes 8-bit RGBA as premultiplied and unassociates it:
// v/a in float, clamped, rounded), and its references are such PNGs. So that the silhouette
// compares like with like, the candidate's PNGs are put through the same division before they
// are measured (`--straight-candidate`: measured as they are). The last round's images stay in
// --images (DIR/last/): two runs at once need their own.
#include "image_quality.hpp"
#include "vantage/engine/image/image_codec.hpp"
#include "shared_models.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;
using namespace vantage;

namespace {

struct NamedModel {
    std::string name, path;  // path under ../shared/models
};

/// The five models.
const std::vector<NamedModel> kModels = {{"Duck", "gltf-sample-assets/Duck/glTF-Binary/Duck.glb"},
                                         {"DamagedHelmet", "gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb"},
                                         {"stanford-bunny", "common-3d-test-models/stanford-bunny.obj"},
                                         {"2CylinderEngine", "assimp-test-models/2CylinderEngine/2CylinderEngine.glb"},
                                         {"armadillo", "odedstein-meshes/armadillo.obj"}};

const char* const kStages[] = {"load", "prepare", "roi", "views", "render", "encode", "total"};
constexpr int kStageCount = 7;

struct Options {
    std::string baseline, candidate;
    int rounds = 3, views = 3, referenceSpp = 1024;
    std::vector<int> sizes{256, 512};
    fs::path cache, images;  // images: where the last round's images stay (default cache/last)
    std::vector<std::string> candidateArgs, only;
    bool baselineAlpha = true;
    bool reuseBaseline = false;  // the baseline's run kept in `images` instead of a new one  // measure the candidate's PNGs divided by alpha again, as the baseline's were
};

/// Runs argv with stdout and stderr to `log`; the exit status (-1: not started) and the wall
/// time in ms. posix_spawn, not system(): no shell in the measured time.
std::pair<int, double> runProcess(const std::vector<std::string>& args, const fs::path& log) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    const auto start = std::chrono::steady_clock::now();
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) return {-1, 0};
    int status = 0;
    waitpid(pid, &status, 0);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : 128, ms};
}

std::string readText(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

/// An 8-bit PNG as displayed (sRGB × alpha); nullopt when it cannot be read. Decoded with the
/// engine's libpng decoder (tested byte-identical to OpenImageIO's), the same for both builds.
/// `divideByAlpha`: each partly covered pixel's colour first divided by its alpha, clamped and
/// rounded to 8 bits, as OpenImageIO's PNG writer did to the baseline's straight colours.
std::optional<bench::DisplayImage> readPng(const fs::path& p, bool divideByAlpha = false) {
    const std::string bytes = readText(p);
    std::string problem;
    const std::optional<engine::Image> image =
        engine::decodeImage({reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()}, problem);
    if (!image || image->channels < 3) return std::nullopt;
    bench::DisplayImage d;
    d.width = image->width, d.height = image->height;
    const size_t n = size_t(d.width) * size_t(d.height), c = size_t(image->channels);
    const uint8_t* px = image->pixels.data();
    d.rgb.resize(n), d.alpha.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const float a = c == 4 ? px[c * i + 3] / 255.f : 1.f;
        auto value = [&](size_t k) {
            const float v = px[c * i + k] / 255.f;
            if (!divideByAlpha || a <= 0 || a >= 1) return v;
            return float(std::lround(std::clamp(v / a, 0.f, 1.f) * 255)) / 255.f;
        };
        d.rgb[i] = {value(0) * a, value(1) * a, value(2) * a};
        d.alpha[i] = a;
    }
    return d;
}

struct Run {
    double stages[kStageCount] = {};
    double wall = 0;
    std::vector<std::string> directions;  // "x,y,z" as the result printed them
    std::vector<fs::path> images;
};

std::string directionText(const nlohmann::json& d) {
    char text[128];
    std::snprintf(text, sizeof text, "%.9g,%.9g,%.9g", d[0].get<double>(), d[1].get<double>(), d[2].get<double>());
    return text;
}

/// A finished `thumbnail` run in `out`: its result's timings, directions and images, and the
/// wall time written beside them.
Run readRun(const fs::path& out) {
    const nlohmann::json r = nlohmann::json::parse(readText(out / "result.json"));
    Run run;
    run.wall = std::atof(readText(out / "wall-ms.txt").c_str());
    for (int s = 0; s < kStageCount; ++s) run.stages[s] = r["timings_ms"].value(kStages[s], 0.0);
    for (const auto& v : r["views"]) {
        run.directions.push_back(directionText(v["direction"]));
        run.images.push_back(out / ("view-" + std::to_string(v["rank"].get<int>()) + ".png"));
    }
    return run;
}

/// One `thumbnail` into `out`; throws with the process's log when it fails.
Run thumbnail(const std::string& binary, const fs::path& model, int size, const Options& o, const std::vector<std::string>& directions,
              const std::vector<std::string>& extra, const fs::path& out) {
    fs::remove_all(out);
    fs::create_directories(out);
    std::vector<std::string> args{binary, "thumbnail", model.string(), "-o", out.string(), "--size", std::to_string(size),
                                  "--views", std::to_string(o.views)};
    if (!directions.empty()) {
        std::string joined;
        for (const auto& d : directions) joined += (joined.empty() ? "" : ";") + d;
        args.insert(args.end(), {"--directions", joined});
    }
    args.insert(args.end(), extra.begin(), extra.end());
    const auto [rc, wall] = runProcess(args, out / "log.txt");
    if (rc != 0) throw std::runtime_error(binary + " thumbnail " + model.string() + " failed (" + std::to_string(rc) + "): " + readText(out / "log.txt"));
    std::ofstream(out / "wall-ms.txt") << wall << "\n";
    return readRun(out);
}

/// The baseline's `render` of one direction at `spp`, cached on disk.
fs::path reference(const Options& o, const fs::path& model, const std::string& rel, int size, const std::string& direction) {
    std::error_code ec;
    const auto bytes = fs::file_size(o.baseline, ec);
    const auto time = fs::last_write_time(o.baseline, ec).time_since_epoch().count();
    const std::string key = o.baseline + "|" + std::to_string(bytes) + "|" + std::to_string(time) + "|" + rel + "|" +
                            std::to_string(size) + "|" + std::to_string(o.referenceSpp) + "|" + direction;
    char name[64];
    std::snprintf(name, sizeof name, "ref-%016zx.png", std::hash<std::string>{}(key));
    const fs::path path = o.cache / name;
    if (fs::exists(path)) return path;
    std::printf("  (rendering the %d-spp reference of %s at %d² from %s: %s)\n", o.referenceSpp, rel.c_str(), size, direction.c_str(),
                path.filename().c_str());
    std::fflush(stdout);
    const fs::path part = o.cache / (std::string(name) + ".part.png");
    const auto [rc, wall] = runProcess({o.baseline, "render", model.string(), "-o", part.string(), "--dir", direction, "--size",
                                        std::to_string(size), "--spp", std::to_string(o.referenceSpp)},
                                       o.cache / "reference-log.txt");
    if (rc != 0) throw std::runtime_error("reference render failed: " + readText(o.cache / "reference-log.txt"));
    fs::rename(part, path);
    std::ofstream(o.cache / "references.txt", std::ios::app) << name << " " << key << " " << wall << " ms\n";
    return path;
}

double median(std::vector<double> v) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct Quality {
    double rmse = 0, ssim = 0;  // means over the views
};

Quality quality(const std::vector<fs::path>& images, const std::vector<fs::path>& references, bool divideByAlpha) {
    Quality q;
    for (size_t i = 0; i < images.size(); ++i) {
        auto a = readPng(references[i]), b = readPng(images[i], divideByAlpha);
        if (!a || !b || a->width != b->width || a->height != b->height) throw std::runtime_error("cannot compare " + images[i].string());
        q.rmse += bench::displayRmse(*a, *b) / double(images.size());
        q.ssim += bench::displaySsim(*a, *b) / double(images.size());
    }
    return q;
}

struct Summary {
    std::string model;
    int size = 0;
    size_t views = 0;
    double totalRatio = 0, wallRatio = 0;
    Quality base, cand;
};

Summary compare(const Options& o, const NamedModel& m, int size) {
    const fs::path model = bench::sharedModels() / m.path;
    const fs::path last = o.images / (m.name + "-" + std::to_string(size));
    std::vector<Run> base, cand;
    std::vector<std::string> directions;
    for (int round = 0; round < o.rounds; ++round) {
        base.push_back(o.reuseBaseline && fs::exists(last / "baseline" / "wall-ms.txt") ? readRun(last / "baseline")
                                                                                         : thumbnail(o.baseline, model, size, o, {}, {}, last / "baseline"));
        if (round == 0) directions = base[0].directions;
        else if (base.back().directions != directions) std::printf("  warning: the baseline chose other directions in round %d\n", round);
        cand.push_back(thumbnail(o.candidate, model, size, o, directions, o.candidateArgs, last / "candidate"));
    }
    std::vector<fs::path> references;
    for (const auto& d : directions) references.push_back(reference(o, model, m.path, size, d));
    Summary s;
    s.model = m.name, s.size = size, s.views = directions.size();
    s.base = quality(base.back().images, references, false);
    s.cand = quality(cand.back().images, references, o.baselineAlpha);

    auto stageMedian = [](const std::vector<Run>& runs, int stage) {
        std::vector<double> v;
        for (const auto& r : runs) v.push_back(stage < kStageCount ? r.stages[stage] : r.wall);
        return median(v);
    };
    auto ratio = [&](int stage) {  // baseline / candidate within each round
        std::vector<double> v;
        for (size_t i = 0; i < base.size(); ++i) {
            const double b = stage < kStageCount ? base[i].stages[stage] : base[i].wall, c = stage < kStageCount ? cand[i].stages[stage] : cand[i].wall;
            v.push_back(c > 0 ? b / c : NAN);
        }
        return median(v);
    };
    const double views = double(directions.size());
    std::printf("%s %d², %zu view%s (the baseline's), medians of %d round%s, ms\n", m.name.c_str(), size, directions.size(),
                directions.size() == 1 ? "" : "s", o.rounds, o.rounds == 1 ? "" : "s");
    std::printf("  %-10s %7s %7s %7s %7s %7s %7s %7s %7s %8s %8s %7s\n", "build", "load", "prepare", "roi", "views", "render", "encode",
                "total", "wall", "ms/view", "RMSE", "SSIM");
    auto row = [&](const char* name, const std::vector<Run>& runs, const Quality& q) {
        std::printf("  %-10s", name);
        for (int st = 0; st <= kStageCount; ++st) std::printf(" %7.0f", stageMedian(runs, st));
        std::printf(" %8.1f %8.4f %7.4f\n", stageMedian(runs, 4) / views, q.rmse, q.ssim);
    };
    row("baseline", base, s.base);
    row("candidate", cand, s.cand);
    std::printf("  %-10s", "base/cand");
    for (int st = 0; st <= kStageCount; ++st) std::printf(" %7.2f", ratio(st));
    std::printf(" %8.2f\n", ratio(4));
    std::fflush(stdout);
    s.totalRatio = ratio(6), s.wallRatio = ratio(kStageCount);
    return s;
}

std::vector<int> parseSizes(const std::string& text) {
    std::vector<int> out;
    std::stringstream s(text);
    std::string item;
    while (std::getline(s, item, ',')) out.push_back(std::atoi(item.c_str()));
    return out;
}

std::vector<std::string> splitWords(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream s(text);
    std::string w;
    while (s >> w) out.push_back(w);
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    o.candidate = (fs::path(VANTAGE_BINARY_DIR) / "vantage").string();
    o.cache = fs::path(VANTAGE_BINARY_DIR) / "bench-cache" / "compare_baseline";
    bool quick = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
            return argv[++i];
        };
        if (a == "--baseline") o.baseline = value();
        else if (a == "--candidate") o.candidate = value();
        else if (a == "--rounds") o.rounds = std::max(1, std::atoi(value().c_str()));
        else if (a == "--views") o.views = std::max(1, std::atoi(value().c_str()));
        else if (a == "--reference-spp") o.referenceSpp = std::max(1, std::atoi(value().c_str()));
        else if (a == "--sizes") o.sizes = parseSizes(value());
        else if (a == "--cache") o.cache = value();
        else if (a == "--images") o.images = value();
        else if (a == "--candidate-args") o.candidateArgs = splitWords(value());
        else if (a == "--quick") quick = true;
        else if (a == "--straight-candidate") o.baselineAlpha = false;
        else if (a == "--reuse-baseline") o.reuseBaseline = true;
        else if (a.rfind("--", 0) == 0) {
            std::fprintf(stderr, "compare_baseline: unknown option %s\n", a.c_str());
            return 2;
        } else o.only.push_back(a);
    }
    if (o.baseline.empty() || !fs::exists(o.baseline) || !fs::exists(o.candidate)) {
        std::fprintf(stderr, "compare_baseline --baseline BIN [--candidate BIN] ...: both binaries must exist (see the file's header)\n");
        return 2;
    }
    o.baseline = fs::absolute(o.baseline).string(), o.candidate = fs::absolute(o.candidate).string();
    if (quick) {
        o.rounds = 1, o.sizes = {256};
        if (o.only.empty()) o.only = {"Duck"};
    }
    for (const auto& name : o.only)
        if (std::none_of(kModels.begin(), kModels.end(), [&](const NamedModel& m) { return m.name == name; })) {
            std::fprintf(stderr, "compare_baseline: unknown model %s; known: Duck DamagedHelmet stanford-bunny 2CylinderEngine armadillo\n",
                         name.c_str());
            return 2;
        }
    if (o.images.empty()) o.images = o.cache / "last";
    fs::create_directories(o.cache);
    std::printf("baseline  %s\ncandidate %s", o.baseline.c_str(), o.candidate.c_str());
    for (const auto& a : o.candidateArgs) std::printf(" %s", a.c_str());
    std::printf("\nmachine   %s\nquality against the baseline's %d-spp render of each view; RMSE and SSIM of the displayed values (sRGB × alpha)%s\n\n",
                bench::machine().c_str(), o.referenceSpp,
                o.baselineAlpha ? ";\n          the candidate's partly covered pixels divided by alpha again, as the baseline's PNGs were" : "");
    std::vector<Summary> all;
    try {
        for (const auto& m : kModels) {
            if (!o.only.empty() && std::find(o.only.begin(), o.only.end(), m.name) == o.only.end()) continue;
            if (!fs::exists(bench::sharedModels() / m.path)) {
                std::printf("%s missing (%s)\n", m.name.c_str(), (bench::sharedModels() / m.path).c_str());
                continue;
            }
            for (int size : o.sizes) all.push_back(compare(o, m, size));
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "compare_baseline: %s\n", e.what());
        return 1;
    }
    std::printf("\n%-16s %5s %5s %11s %10s %11s %11s %11s %11s\n", "model", "size", "views", "total ×less", "wall ×less", "RMSE base",
                "RMSE cand", "SSIM base", "SSIM cand");
    double logTotal = 0, logWall = 0;
    for (const auto& s : all) {
        std::printf("%-16s %5d %5zu %11.2f %10.2f %11.4f %11.4f %11.4f %11.4f\n", s.model.c_str(), s.size, s.views, s.totalRatio, s.wallRatio,
                    s.base.rmse, s.cand.rmse, s.base.ssim, s.cand.ssim);
        logTotal += std::log(s.totalRatio), logWall += std::log(s.wallRatio);
    }
    if (!all.empty())
        std::printf("geometric mean: total %.2f× less, wall %.2f× less (the issue's target: 3× at equal or better RMSE and SSIM)\n",
                    std::exp(logTotal / double(all.size())), std::exp(logWall / double(all.size())));
    std::printf("machine: %s\n", bench::machine().c_str());
    return 0;
}
