// engine/image: the libpng and libjpeg-turbo decoders give what OpenImageIO (the module, the
// reference) gives, on every texture of the shared models and on PNG variants written here;
// the encoders round-trip; corrupt bytes are a problem, never a crash.
#include "vantage/engine/image/image_codec.hpp"
#include "vantage/engine/image/oiio_module.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <png.h>
#include <cstdio>  // jpeglib.h needs FILE
#include <jpeglib.h>

#include "vantage/engine/load/load.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

using namespace vantage;
namespace fs = std::filesystem;

namespace {

fs::path sharedModels() { return fs::path(VANTAGE_SOURCE_DIR) / ".." / "shared" / "models"; }

std::vector<uint8_t> readBytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

/// The embedded images of a GLB (JSON chunk's images → buffer views of the BIN chunk).
std::vector<std::vector<uint8_t>> glbImages(const fs::path& p) {
    std::vector<uint8_t> b = readBytes(p);
    auto u32 = [&](size_t at) { uint32_t v; std::memcpy(&v, b.data() + at, 4); return v; };
    if (b.size() < 20) return {};
    const size_t jsonLength = u32(12), binStart = 20 + jsonLength + 8;
    auto j = nlohmann::json::parse(std::string(b.begin() + 20, b.begin() + 20 + long(jsonLength)));
    std::vector<std::vector<uint8_t>> out;
    for (const auto& image : j.value("images", nlohmann::json::array())) {
        if (!image.contains("bufferView")) continue;
        const auto& view = j["bufferViews"][image["bufferView"].get<size_t>()];
        const size_t offset = binStart + view.value("byteOffset", size_t(0));
        out.emplace_back(b.begin() + long(offset), b.begin() + long(offset + view["byteLength"].get<size_t>()));
    }
    return out;
}

/// PNG bytes written by libpng with the given IHDR; `rows` hold the packed samples.
std::vector<uint8_t> writePng(int w, int h, int bitDepth, int colorType, bool interlaced, const std::vector<uint8_t>& data,
                              const std::vector<png_color>& palette = {}, const std::vector<uint8_t>& trnsAlpha = {},
                              const png_color_16* trnsColor = nullptr) {
    std::vector<uint8_t> out;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    png_set_write_fn(
        png, &out, [](png_structp p, png_bytep d, size_t n) {
            auto* o = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(p));
            o->insert(o->end(), d, d + n);
        },
        nullptr);
    png_set_IHDR(png, info, png_uint_32(w), png_uint_32(h), bitDepth, colorType,
                 interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (!palette.empty()) png_set_PLTE(png, info, palette.data(), int(palette.size()));
    if (!trnsAlpha.empty() || trnsColor)
        png_set_tRNS(png, info, trnsAlpha.empty() ? nullptr : trnsAlpha.data(), int(trnsAlpha.size()), trnsColor);
    png_write_info(png, info);
    const size_t stride = data.size() / size_t(h);
    std::vector<png_bytep> rows(static_cast<size_t>(h));
    for (size_t y = 0; y < rows.size(); ++y) rows[y] = const_cast<png_bytep>(data.data() + y * stride);
    png_write_image(png, rows.data());
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return out;
}

std::vector<uint8_t> ramp(size_t n, uint32_t seed) {
    std::vector<uint8_t> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = uint8_t((i * 2654435761u + seed) >> 7);
    return v;
}

/// Ours and OpenImageIO's decode of the same bytes: header and every byte alike.
void expectSameAsOpenImageIo(const std::vector<uint8_t>& bytes, const std::string& what) {
    SCOPED_TRACE(what);
    std::string problem;
    auto header = engine::readImageHeader(bytes, problem);
    ASSERT_TRUE(header) << problem;
    auto ours = engine::decodeImage(bytes, problem);
    ASSERT_TRUE(ours) << problem;
    EXPECT_EQ(ours->width, header->width);
    EXPECT_EQ(ours->height, header->height);
    EXPECT_EQ(ours->channels, header->channels);
    auto reference = engine::oiio::decode(bytes, *header, problem);
    ASSERT_TRUE(reference) << problem;
    ASSERT_EQ(ours->pixels.size(), reference->pixels.size());
    size_t differ = 0;
    for (size_t i = 0; i < ours->pixels.size(); ++i) differ += ours->pixels[i] != reference->pixels[i];
    EXPECT_EQ(differ, 0u) << "of " << ours->pixels.size() << " samples";
}

}  // namespace

TEST(ImageCodec, EverySharedTextureDecodesAsOpenImageIoDecodesIt) {
    if (!fs::exists(sharedModels())) GTEST_SKIP() << "../shared/models is absent";
    if (!engine::oiio::moduleProblem().empty()) GTEST_SKIP() << engine::oiio::moduleProblem();
    size_t files = 0;
    for (const auto& e : fs::recursive_directory_iterator(sharedModels())) {
        std::string ext = e.path().extension().string();
        for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") expectSameAsOpenImageIo(readBytes(e.path()), e.path().string()), ++files;
    }
    const fs::path helmet = sharedModels() / "gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb";
    if (fs::exists(helmet)) {
        auto images = glbImages(helmet);
        EXPECT_EQ(images.size(), 5u);
        for (size_t i = 0; i < images.size(); ++i) expectSameAsOpenImageIo(images[i], "DamagedHelmet image " + std::to_string(i));
        files += images.size();
    }
    EXPECT_GE(files, 16u);
}

TEST(ImageCodec, PngVariantsDecodeAsOpenImageIoDecodesThem) {
    if (!engine::oiio::moduleProblem().empty()) GTEST_SKIP() << engine::oiio::moduleProblem();
    const int w = 37, h = 23;  // odd sizes: interlacing's passes and sub-byte rows end mid-byte
    expectSameAsOpenImageIo(writePng(w, h, 16, PNG_COLOR_TYPE_RGB, false, ramp(size_t(w * h * 6), 1)), "16-bit RGB");
    expectSameAsOpenImageIo(writePng(w, h, 16, PNG_COLOR_TYPE_GRAY_ALPHA, false, ramp(size_t(w * h * 4), 2)), "16-bit grey+alpha");
    expectSameAsOpenImageIo(writePng(w, h, 8, PNG_COLOR_TYPE_RGB_ALPHA, true, ramp(size_t(w * h * 4), 3)), "interlaced RGBA");
    expectSameAsOpenImageIo(writePng(w, h, 8, PNG_COLOR_TYPE_GRAY, false, ramp(size_t(w * h), 4)), "grey");
    expectSameAsOpenImageIo(writePng(w, h, 1, PNG_COLOR_TYPE_GRAY, true, ramp(size_t((w + 7) / 8 * h), 5)), "1-bit grey, interlaced");
    std::vector<png_color> palette(16);
    for (size_t i = 0; i < palette.size(); ++i) palette[i] = {uint8_t(i * 16), uint8_t(255 - i * 9), uint8_t(i * i)};
    std::vector<uint8_t> alpha = {0, 40, 128, 255, 7};
    expectSameAsOpenImageIo(writePng(w, h, 4, PNG_COLOR_TYPE_PALETTE, false, ramp(size_t((w + 1) / 2 * h), 6), palette, alpha),
                            "4-bit palette with tRNS");
    png_color_16 key{};
    key.red = 0x40, key.green = 0x80, key.blue = 0xC0;
    std::vector<uint8_t> rgb = ramp(size_t(w * h * 3), 7);
    rgb[0] = 0x40, rgb[1] = 0x80, rgb[2] = 0xC0;  // one pixel is the transparent colour
    expectSameAsOpenImageIo(writePng(w, h, 8, PNG_COLOR_TYPE_RGB, false, rgb, {}, {}, &key), "RGB with a tRNS colour");
}

TEST(ImageCodec, PngRoundTripsAndOpenImageIoReadsWhatItWrites) {
    for (int channels = 1; channels <= 4; ++channels) {
        SCOPED_TRACE(channels);
        engine::Image image;
        image.width = 19, image.height = 11, image.channels = channels;
        image.pixels = ramp(size_t(19 * 11 * channels), uint32_t(channels));
        const std::vector<uint8_t> png = engine::encodePng(image);
        std::string problem;
        auto back = engine::decodeImage(png, problem);
        ASSERT_TRUE(back) << problem;
        EXPECT_EQ(back->channels, channels);
        EXPECT_EQ(back->pixels, image.pixels);
        if (engine::oiio::moduleProblem().empty()) expectSameAsOpenImageIo(png, "our PNG");
    }
}

TEST(ImageCodec, JpegEncodesWithinItsQuantisationErrorAndDecodesAsOpenImageIoDoes) {
    engine::Image image;
    image.width = 64, image.height = 48, image.channels = 3;
    image.pixels.resize(64 * 48 * 3);
    for (int y = 0; y < 48; ++y)  // smooth: JPEG's error there is a few levels at quality 90
        for (int x = 0; x < 64; ++x)
            for (int c = 0; c < 3; ++c) image.pixels[size_t((y * 64 + x) * 3 + c)] = uint8_t(40 + x * 2 + y * (c + 1));
    const std::vector<uint8_t> jpeg = engine::encodeJpeg(image, 90);
    std::string problem;
    auto back = engine::decodeImage(jpeg, problem);
    ASSERT_TRUE(back) << problem;
    ASSERT_EQ(back->pixels.size(), image.pixels.size());
    double sum = 0;
    for (size_t i = 0; i < image.pixels.size(); ++i) sum += std::abs(int(back->pixels[i]) - int(image.pixels[i]));
    EXPECT_LT(sum / double(image.pixels.size()), 3.0);
    EXPECT_EQ(engine::encodeJpeg(image, 90), jpeg);  // fixed settings: the same bytes
    EXPECT_LT(engine::encodeJpeg(image, 30).size(), jpeg.size());
    if (engine::oiio::moduleProblem().empty()) expectSameAsOpenImageIo(jpeg, "our JPEG");
    image.channels = 1, image.pixels.resize(64 * 48);
    expectSameAsOpenImageIo(engine::encodeJpeg(image, 90), "grey JPEG");
}

TEST(ImageCodec, CmykJpegGoesToOpenImageIo) {
    if (!engine::oiio::moduleProblem().empty()) GTEST_SKIP() << engine::oiio::moduleProblem();
    // A 4-component Adobe JPEG written by libjpeg itself: libjpeg cannot make it RGB.
    jpeg_compress_struct c{};
    jpeg_error_mgr err{};
    c.err = jpeg_std_error(&err);
    jpeg_create_compress(&c);
    unsigned char* buffer = nullptr;
    unsigned long size = 0;
    jpeg_mem_dest(&c, &buffer, &size);
    c.image_width = 16, c.image_height = 8, c.input_components = 4, c.in_color_space = JCS_CMYK;
    jpeg_set_defaults(&c);
    jpeg_start_compress(&c, TRUE);
    std::vector<uint8_t> row = ramp(16 * 4, 9);
    while (c.next_scanline < c.image_height) {
        JSAMPROW r = row.data();
        jpeg_write_scanlines(&c, &r, 1);
    }
    jpeg_finish_compress(&c);
    std::vector<uint8_t> bytes(buffer, buffer + size);
    jpeg_destroy_compress(&c);
    std::free(buffer);
    std::string problem;
    auto h = engine::readImageHeader(bytes, problem);
    ASSERT_TRUE(h) << problem;
    EXPECT_EQ(h->channels, 3);
    auto image = engine::decodeImage(bytes, problem);
    ASSERT_TRUE(image) << problem;
    EXPECT_EQ(image->width, 16);
    EXPECT_EQ(image->channels, 3);
}

TEST(ImageCodec, CorruptAndTruncatedBytesAreAProblemNotACrash) {
    engine::Image image;
    image.width = 40, image.height = 30, image.channels = 3;
    image.pixels = ramp(40 * 30 * 3, 11);
    for (const std::vector<uint8_t>& good : {engine::encodePng(image), engine::encodeJpeg(image, 80)}) {
        for (size_t cut : {size_t(4), size_t(20), good.size() / 2, good.size() - 3}) {
            std::vector<uint8_t> bytes(good.begin(), good.begin() + long(cut));
            std::string problem;
            auto h = engine::readImageHeader(bytes, problem);
            auto decoded = engine::decodeImage(bytes, problem);
            EXPECT_FALSE(decoded && !h);
            if (cut < good.size() / 2) {
                EXPECT_FALSE(decoded) << cut;
            }
            if (!decoded) {
                EXPECT_FALSE(problem.empty());
            }
        }
        std::vector<uint8_t> flipped = good;
        for (size_t i = good.size() / 3; i < good.size() / 3 + 8; ++i) flipped[i] ^= 0x5A;
        std::string problem;
        (void)engine::decodeImage(flipped, problem);  // any outcome but a crash
    }
    std::string problem;
    EXPECT_FALSE(engine::readImageHeader(std::vector<uint8_t>{1, 2, 3}, problem));
    EXPECT_EQ(problem, "not a recognised image format");
}

TEST(ImageCodec, PngAndJpegAloneNeverLoadTheOpenImageIoModule) {
    // ctest runs each test in a process of its own; run alone, this one sees a fresh process.
    if (engine::oiio::moduleLoaded()) GTEST_SKIP() << "an earlier test in this process loaded the module";
    engine::Image image;
    image.width = 8, image.height = 8, image.channels = 3;
    image.pixels = ramp(8 * 8 * 3, 13);
    std::string problem;
    EXPECT_TRUE(engine::decodeImage(engine::encodePng(image), problem));
    EXPECT_TRUE(engine::decodeImage(engine::encodeJpeg(image, 90), problem));
    EXPECT_FALSE(engine::oiio::moduleLoaded());
    EXPECT_TRUE(engine::oiio::moduleProblem().empty()) << engine::oiio::moduleProblem();
    EXPECT_TRUE(engine::oiio::moduleLoaded());
}

TEST(ImageReduction, TheRuleKeepsTheLargerSideAtLeastTheTarget) {
    EXPECT_EQ(engine::reductionFor(2048, 2048, 0), 0);
    EXPECT_EQ(engine::reductionFor(2048, 2048, 1024), 1);
    EXPECT_EQ(engine::reductionFor(2048, 2048, 1025), 0);
    EXPECT_EQ(engine::reductionFor(2048, 2048, 512), 2);
    EXPECT_EQ(engine::reductionFor(2048, 512, 300), 2);  // the larger side counts
    EXPECT_EQ(engine::reductionFor(2048, 2048, 16), 3);  // at most 1/8, JPEG's smallest scale
    EXPECT_EQ(engine::reductionFor(300, 200, 512), 0);
}

TEST(ImageReduction, ABoxFilterWithSmallerBlocksAtTheEdges) {
    engine::Image in;
    in.width = 3, in.height = 3, in.channels = 1;
    in.pixels = {0, 10, 100, 20, 31, 200, 7, 9, 255};
    engine::Image out = engine::reduceImage(in, 1);
    ASSERT_EQ(out.width, 2);
    ASSERT_EQ(out.height, 2);
    // (0 + 10 + 20 + 31) / 4 = 15.25; (100 + 200) / 2; (7 + 9) / 2; 255 alone
    EXPECT_EQ(out.pixels, (std::vector<uint8_t>{15, 150, 8, 255}));
}

TEST(ImageReduction, PngIsDecodedWholeThenReducedAndJpegInTheDctAgreesWithThat) {
    engine::Image image;
    image.width = 101, image.height = 67, image.channels = 4;
    image.pixels = ramp(size_t(101 * 67 * 4), 21);
    const std::vector<uint8_t> png = engine::encodePng(image);
    std::string problem;
    for (int r = 1; r <= 3; ++r) {
        auto reduced = engine::decodeImage(png, problem, r);
        ASSERT_TRUE(reduced) << problem;
        EXPECT_EQ(reduced->pixels, engine::reduceImage(image, r).pixels) << r;
    }
    // JPEG's DCT scaling against the whole decode, box-reduced: the two filters (the DCT's
    // low-pass and a box) differ by about a level on average (printed below per image and
    // scale); a wrong scale, offset or channel order would be tens of levels off.
    std::vector<std::pair<std::string, std::vector<uint8_t>>> jpegs;
    const fs::path helmet = sharedModels() / "gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb";
    if (fs::exists(helmet))
        for (auto& bytes : glbImages(helmet)) jpegs.emplace_back("DamagedHelmet image " + std::to_string(jpegs.size()), bytes);
    engine::Image smooth;
    smooth.width = 200, smooth.height = 120, smooth.channels = 3;
    for (int y = 0; y < 120; ++y)
        for (int x = 0; x < 200; ++x)
            for (int c = 0; c < 3; ++c)
                smooth.pixels.push_back(uint8_t(128 + 100 * std::sin(0.05 * x * (c + 1)) * std::cos(0.07 * y)));
    jpegs.emplace_back("a smooth synthetic JPEG", engine::encodeJpeg(smooth, 92));
    for (const auto& [name, bytes] : jpegs) {
        auto whole = engine::decodeImage(bytes, problem);
        ASSERT_TRUE(whole) << name << ": " << problem;
        for (int r = 1; r <= 3; ++r) {
            SCOPED_TRACE(name + " at 1/" + std::to_string(1 << r));
            auto scaled = engine::decodeImage(bytes, problem, r);
            ASSERT_TRUE(scaled) << problem;
            engine::Image boxed = engine::reduceImage(*whole, r);
            ASSERT_EQ(scaled->width, boxed.width);
            ASSERT_EQ(scaled->height, boxed.height);
            ASSERT_EQ(scaled->pixels.size(), boxed.pixels.size());
            double sum = 0;
            size_t far = 0;
            for (size_t i = 0; i < boxed.pixels.size(); ++i) {
                int d = std::abs(int(scaled->pixels[i]) - int(boxed.pixels[i]));
                sum += d, far += d > 12;
            }
            std::printf("%s at 1/%d: mean |DCT-scaled - box| %.3f levels, %.4f %% over 12\n", name.c_str(), 1 << r,
                        sum / double(boxed.pixels.size()), 100.0 * double(far) / double(boxed.pixels.size()));
            EXPECT_LT(sum / double(boxed.pixels.size()), 1.0);
            EXPECT_LT(double(far) / double(boxed.pixels.size()), 0.005);
        }
    }
}

TEST(ImageReduction, TheLoaderDecodesTexturesAtTheTargetSize) {
    const fs::path helmet = sharedModels() / "gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb";
    if (!fs::exists(helmet)) GTEST_SKIP() << "../shared/models is absent";
    engine::MemoryFileSet files;
    std::vector<uint8_t> bytes = readBytes(helmet);
    files.add("helmet.glb", std::string(bytes.begin(), bytes.end()));
    engine::LoadLimits limits;
    limits.textureTargetSize = 512;  // a 128² thumbnail's (four times the view)
    engine::Scene scene = engine::loadScene(files, "helmet.glb", limits);
    ASSERT_EQ(scene.images.size(), 5u);
    for (const auto& image : scene.images) {
        EXPECT_EQ(image.width, 512) << image.name;
        EXPECT_EQ(image.height, 512) << image.name;
    }
    limits.textureTargetSize = 0;
    EXPECT_EQ(engine::loadScene(files, "helmet.glb", limits).images[0].width, 2048);
}
