#include "gallery_command.hpp"

#include "directory_file_set.hpp"
#include "model_files.hpp"

#include "vantage/engine/core/error.hpp"
#include "vantage/engine/load/load.hpp"
#include "vantage/engine/mesh/prepare.hpp"
#include "vantage/engine/roi/roi.hpp"
#include "vantage/engine/views/views.hpp"
#include "vantage/render/heatmap.hpp"
#include "vantage/render/render.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "commands.hpp"
#include <CLI/CLI.hpp>
#include <memory>

namespace vantage::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

struct Tile {
    std::string caption;  // under the image in the HTML and on the sheet
    render::FloatImage image;
    std::string file;     // relative to OUT_DIR
};

struct Row {
    std::string name, facts, error;
    std::vector<Tile> tiles;
    std::vector<std::pair<std::string, double>> timings;
    double totalMs = 0;
};

/// A 3 × 5 pixel font for the contact sheet's captions (digits, capitals, a few signs): the
/// sheet is one PNG with no font library in the dependencies.
const std::array<uint16_t, 128>& glyphs() {
    static const std::array<uint16_t, 128> g = [] {
        std::array<uint16_t, 128> t{};
        auto set = [&](char c, const char* rows) {  // 5 rows of 3 bits, '#' on
            uint16_t bits = 0;
            for (int i = 0; i < 15; ++i) bits = uint16_t(bits | ((rows[i] == '#') << i));
            t[size_t(c)] = bits;
        };
        set('0', "####.##.##.####"); set('1', ".#.##..#..#.###"); set('2', "###..#####..###");
        set('3', "###..####..####"); set('4', "#.##.####..#..#"); set('5', "####..###..####");
        set('6', "####..####.####"); set('7', "###..#..#..#..#"); set('8', "####.#####.####");
        set('9', "####.####..####"); set('A', ".#.#.#####.##.#"); set('B', "##.#.###.#.###.");
        set('C', "####..#..#..###"); set('D', "##.#.##.##.###."); set('E', "####..####..###");
        set('F', "####..####..#.."); set('G', "####..#.##.####"); set('H', "#.##.#####.##.#");
        set('I', "###.#..#..#.###"); set('J', "..#..#..##.####"); set('K', "#.##.###.#.##.#");
        set('L', "#..#..#..#..###"); set('M', "#.########.##.#"); set('N', "##.#.##.##.##.#");
        set('O', "####.##.##.####"); set('P', "####.#####..#.."); set('Q', "####.##.####..#");
        set('R', "####.###.#.##.#"); set('S', "####..###..####"); set('T', "###.#..#..#..#.");
        set('U', "#.##.##.##.####"); set('V', "#.##.##.##.#.#."); set('W', "#.##.########.#");
        set('X', "#.##.#.#.#.##.#"); set('Y', "#.##.#.#..#..#."); set('Z', "###..#.#.#..###");
        set('.', ".............#."); set('-', "......###......"); set('%', "#.#..#.#.#..#.#");
        set(':', "....#.....#...."); set('/', "..#..#.#.#..#.."); set('_', "............###");
        return t;
    }();
    return g;
}

void drawText(render::FloatImage& img, int x0, int y0, const std::string& text, int scale = 2) {
    int x = x0;
    for (char ch : text) {
        char c = char(std::toupper(static_cast<unsigned char>(ch)));
        uint16_t bits = size_t(c) < 128 ? glyphs()[size_t(c)] : 0;
        for (int r = 0; r < 5; ++r)
            for (int col = 0; col < 3; ++col)
                if (bits >> (r * 3 + col) & 1)
                    for (int dy = 0; dy < scale; ++dy)
                        for (int dx = 0; dx < scale; ++dx) {
                            int px = x + col * scale + dx, py = y0 + r * scale + dy;
                            if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
                            float* p = &img.rgba[4 * (size_t(py) * size_t(img.width) + size_t(px))];
                            p[0] = p[1] = p[2] = 0.02f, p[3] = 1;
                        }
        x += 4 * scale;
        if (x > img.width) break;
    }
}

/// Copies `src` (straight alpha) over a white sheet at (x, y).
void blit(render::FloatImage& sheet, const render::FloatImage& src, int x0, int y0) {
    for (int y = 0; y < src.height; ++y)
        for (int x = 0; x < src.width; ++x) {
            int sx = x0 + x, sy = y0 + y;
            if (sx >= sheet.width || sy >= sheet.height) continue;
            const float* s = &src.rgba[4 * (size_t(y) * size_t(src.width) + size_t(x))];
            float* d = &sheet.rgba[4 * (size_t(sy) * size_t(sheet.width) + size_t(sx))];
            for (int k = 0; k < 3; ++k) d[k] = s[k] * s[3] + d[k] * (1 - s[3]);
            d[3] = 1;
        }
}

std::string htmlEscape(const std::string& s) {
    std::string o;
    for (char c : s) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
    return o;
}

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

Row runModel(const fs::path& path, const fs::path& root, const fs::path& out, const GalleryOptions& o) {
    Row row;
    row.name = path.lexically_relative(root).string();  // a link keeps its own name
    const auto start = Clock::now();
    std::string stem = row.name;
    std::replace(stem.begin(), stem.end(), '/', '_');
    try {
        engine::LoadLimits limits;
        const ModelLocation at = locateModel(path.string());  // a link in the folder is followed
        DirectoryFileSet files = modelFileSet(at, limits.maxUploadBytes);
        auto t = Clock::now();
        engine::Scene scene = engine::loadScene(files, at.asked, limits);
        row.timings.emplace_back("load", msSince(t));
        t = Clock::now();
        engine::Surface surface = engine::prepare(scene);
        row.timings.emplace_back("prepare", msSince(t));
        t = Clock::now();
        const bool points = surface.isPointCloud();  // no surface: no regions of interest, the camera prior's views
        engine::RoiResult roi = points ? engine::RoiResult{} : engine::computeRoi(surface, engine::samplePaint(scene));
        row.timings.emplace_back("roi", msSince(t));
        t = Clock::now();
        engine::ViewOptions viewOptions;
        engine::applyUpPolicy(viewOptions, scene.format, std::nullopt);
        engine::ViewResult views =
            points ? engine::cameraPriorViews(surface.boundingSphere, viewOptions) : engine::selectViews(surface, roi, viewOptions);
        row.timings.emplace_back("views", msSince(t));
        row.facts = (points ? std::to_string(surface.mesh.positions.size()) + " points (a point cloud), " : std::string()) +
                    std::to_string(surface.mesh.triangles.size()) + " triangles, " + std::to_string(surface.components.count) +
                    " components, " + (roi.limbLike ? "limb-like" : "not limb-like") + ", " +
                    std::to_string(views.symmetryPlanes.size()) + " symmetry plane(s), covered " + fmt("%.0f%%", 100 * views.coveredInterest) +
                    ", up " + fmt("(%.2f, ", views.up.x) + fmt("%.2f, ", views.up.y) + fmt("%.2f)", views.up.z) + " " +
                    engine::upSourceName(views.upEstimate.source) + fmt(" (confidence %.2f)", views.upEstimate.confidence);

        render::RenderOptions ro;
        ro.up = views.up;
        ro.width = ro.height = o.size;
        ro.samplesPerPixel = o.samplesPerPixel;
        t = Clock::now();
        if (!points) {
            engine::Scene painted = render::heatmapScene(surface, roi.interest);
            render::Renderer heat(painted);
            row.tiles.push_back({"interest", heat.render(heat.frame(views.views.at(0).direction, ro), ro).image, ""});
        }
        render::Renderer renderer(scene, {surface.pointSpacing});
        for (size_t i = 0; i < views.views.size(); ++i) {
            const auto& v = views.views[i];
            row.tiles.push_back({"view " + std::to_string(i + 1) + " gain " + fmt("%.0f%%", 100 * v.interestGain) + " az " +
                                     fmt("%.0f", v.azimuthDeg) + " el " + fmt("%.0f", v.elevationDeg),
                                 renderer.render(renderer.frame(v.direction, ro), ro).image, ""});
        }
        // The fixed directions of other thumbnailers, from the centre towards the camera:
        // f3d looks along (-1, -0.5, -1); model-viewer orbits at azimuth 0°, polar 75°.
        const float polar = 75.f * 3.14159265f / 180;
        row.tiles.push_back({"f3d default", renderer.render(renderer.frame({1, 0.5f, 1}, ro), ro).image, ""});
        row.tiles.push_back({"model-viewer default",
                             renderer.render(renderer.frame({0, std::cos(polar), std::sin(polar)}, ro), ro).image, ""});
        row.timings.emplace_back("render", msSince(t));
        for (size_t i = 0; i < row.tiles.size(); ++i) {
            row.tiles[i].file = "img/" + stem + "-" + std::to_string(i) + ".png";
            auto bytes = render::encodeImage(row.tiles[i].image, render::ImageFormat::Png);
            std::ofstream(out / row.tiles[i].file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
        }
    } catch (const std::exception& e) {
        const auto* err = dynamic_cast<const engine::Error*>(&e);
        row.error = (err ? std::string(engine::errorCodeName(err->code())) : std::string("internal")) + ": " + e.what();
    }
    row.totalMs = msSince(start);
    return row;
}

}  // namespace

int runGallery(const std::string& modelsDir, const std::string& outDir, const GalleryOptions& o) {
    const fs::path root(modelsDir), out(outDir);
    std::error_code ec;
    if (!fs::is_directory(root, ec)) throw engine::Error(engine::ErrorCode::InvalidInput, "'" + modelsDir + "' is not a folder");
    fs::create_directories(out / "img", ec);
    if (ec) throw engine::Error(engine::ErrorCode::InvalidInput, "cannot create '" + outDir + "'");
    std::vector<fs::path> models;
    for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        std::string ext = it->path().extension().string();
        for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        for (const char* known : {".glb", ".gltf", ".obj", ".stl", ".ply", ".off", ".3mf"})
            if (it->is_regular_file() && ext == known) models.push_back(it->path());
    }
    std::sort(models.begin(), models.end());
    std::vector<Row> rows;
    for (const auto& m : models) {
        rows.push_back(runModel(m, root, out, o));
        std::fprintf(stderr, "%-70s %6.0f ms %s\n", rows.back().name.c_str(), rows.back().totalMs, rows.back().error.c_str());
    }

    int failures = 0;
    std::vector<double> times;
    double total = 0;
    for (const auto& r : rows) {
        failures += !r.error.empty();
        times.push_back(r.totalMs);
        total += r.totalMs;
    }
    std::sort(times.begin(), times.end());
    const double median = times.empty() ? 0 : times[times.size() / 2];

    // The contact sheet: one row per model, a caption band above each row.
    size_t columns = 1;
    for (const auto& r : rows) columns = std::max(columns, r.tiles.size());
    const int band = 14, gap = 4;
    render::FloatImage sheet;
    sheet.width = int(columns) * (o.size + gap) + gap;
    sheet.height = int(rows.size()) * (o.size + band + gap) + gap;
    sheet.rgba.assign(size_t(sheet.width) * size_t(sheet.height) * 4, 1.f);
    for (size_t i = 0; i < rows.size(); ++i) {
        const int y = gap + int(i) * (o.size + band + gap);
        drawText(sheet, gap, y + 2, rows[i].name + (rows[i].error.empty() ? "" : "  FAILED"));
        for (size_t k = 0; k < rows[i].tiles.size(); ++k) blit(sheet, rows[i].tiles[k].image, gap + int(k) * (o.size + gap), y + band);
    }
    if (!rows.empty()) {
        auto bytes = render::encodeImage(sheet, render::ImageFormat::Png, {render::ToneMap::Linear});
        std::ofstream(out / "contact-sheet.png", std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }

    std::ostringstream html;
    html << "<!doctype html><html><head><meta charset=\"utf-8\"><title>Vantage gallery</title><style>"
            "body{font-family:sans-serif;margin:1em}table{border-collapse:collapse}td{vertical-align:top;padding:4px;border-top:1px solid #ddd}"
            "figure{display:inline-block;margin:2px;text-align:center;font-size:11px}img{display:block;background:#fff;border:1px solid #eee}"
            ".err{color:#b00}.facts{font-size:12px;color:#444;max-width:14em}</style></head><body>"
         << "<h1>Vantage gallery</h1><p>" << rows.size() << " models, " << failures << " failed; total " << fmt("%.1f", total / 1000)
         << " s, median " << fmt("%.0f", median) << " ms per model (" << o.size << "² images, " << o.samplesPerPixel
         << " spp). Each row: the regions of interest (red = most interesting) from the best view, the chosen views in rank order "
            "with their interest gain, then the same model from f3d's default direction and model-viewer's default orbit.</p><table>";
    for (const auto& r : rows) {
        html << "<tr><td><b>" << htmlEscape(r.name) << "</b><div class=\"facts\">" << htmlEscape(r.facts) << "<br>";
        for (const auto& [stage, ms] : r.timings) html << htmlEscape(stage) << " " << fmt("%.0f", ms) << " ms<br>";
        html << "total " << fmt("%.0f", r.totalMs) << " ms</div></td><td>";
        if (!r.error.empty()) html << "<p class=\"err\">" << htmlEscape(r.error) << "</p>";
        for (const auto& t : r.tiles)
            html << "<figure><img src=\"" << t.file << "\" width=\"" << o.size << "\" height=\"" << o.size << "\" alt=\"" << htmlEscape(t.caption)
                 << "\"><figcaption>" << htmlEscape(t.caption) << "</figcaption></figure>";
        html << "</td></tr>";
    }
    html << "</table><p><img src=\"contact-sheet.png\" alt=\"contact sheet\"></p></body></html>\n";
    std::ofstream(out / "index.html") << html.str();
    std::fprintf(stderr, "gallery: %zu models, %d failed, total %.1f s, median %.0f ms; %s/index.html\n", rows.size(), failures,
                 total / 1000, median, outDir.c_str());
    return failures;
}

Command addGalleryCommand(CLI::App& app) {
    struct State { std::string models, out; GalleryOptions options; };
    auto s = std::make_shared<State>();
    auto* cmd = app.add_subcommand("gallery", "Every model of a folder: heat map, chosen views and fixed-angle renders; index.html and contact-sheet.png");
    cmd->add_option("MODELS_DIR", s->models, "where to find .glb, .gltf, .obj, .stl, .ply, .off and .3mf files")->required();
    cmd->add_option("OUT_DIR", s->out, "where to write index.html, contact-sheet.png and img/")->required();
    cmd->add_option("--size", s->options.size, "pixels per image")->check(CLI::Range(32, 1024));
    cmd->add_option("--spp", s->options.samplesPerPixel, "samples per pixel")->check(CLI::Range(1, 4096));
    return {cmd, [s] {
                runGallery(s->models, s->out, s->options);
                return 0;  // a model that fails is a row of the gallery, not a failure of the run
            }};
}

}  // namespace vantage::cli
