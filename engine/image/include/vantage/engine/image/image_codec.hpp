// Image files in memory: PNG and JPEG decoded and encoded here with libpng and libjpeg-turbo;
// every other format (WebP, EXR, HDR, TIFF, BMP, …) through OpenImageIO in a module loaded only
// when one is met (oiio_module.hpp). The format is told by the bytes, never by a name.
#pragma once

#include "vantage/engine/core/scene.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vantage::engine {

enum class ImageFileFormat { Png, Jpeg, Webp, Bmp, Gif, Exr, Hdr, Tiff, Heif, Dds, Tga, Unknown };

/// The format by its magic bytes (TGA, which has none, by its header's image type).
ImageFileFormat imageFileFormatOf(std::span<const uint8_t>);

/// The file name extension OpenImageIO knows the format by (".webp"), or nullptr for Unknown.
const char* imageFileExtension(ImageFileFormat);

/// What the header says, before any pixel is decoded: the size, and the channels decoding gives
/// (1 grey, 2 grey + alpha, 3 RGB, 4 RGBA; a palette or a tRNS chunk expanded).
struct ImageHeader {
    ImageFileFormat format = ImageFileFormat::Unknown;
    int width = 0, height = 0, channels = 0;
};

/// The header alone; std::nullopt with `problem` ("not a recognised image format", "cannot be
/// decoded: …") when the bytes are no usable image. Undecodable bytes are a reason, not an error.
std::optional<ImageHeader> readImageHeader(std::span<const uint8_t>, std::string& problem);

/// Decodes to 8 bits per channel, straight alpha, rows top to bottom, at most 4 channels
/// (Image::name and mimeType are left empty); std::nullopt with `problem` when the header or
/// the pixel data is corrupt or truncated. The caller bounds width × height from the header first.
/// With reduction r (0–3) the image is 2^r times smaller each way (sizes round up): JPEG scaled
/// in the DCT (libjpeg-turbo's 1/2, 1/4, 1/8), every other format decoded whole then reduced
/// by reduceImage.
std::optional<Image> decodeImage(std::span<const uint8_t>, std::string& problem, int reduction = 0);

/// Box reduction by 2^reduction each way: every output pixel the rounded mean of its block of
/// the input (smaller blocks along the right and bottom edges), of the stored 8-bit values as
/// JPEG's DCT scaling averages them. #pixels of the result: ceil(w / 2^r) × ceil(h / 2^r) × channels.
Image reduceImage(const Image&, int reduction);

/// The largest reduction r ≤ 3 whose image keeps its larger side ≥ targetSize pixels
/// (max(w, h) / 2^r ≥ targetSize); 0 when targetSize ≤ 0 (full resolution).
int reductionFor(int width, int height, int targetSize);

/// PNG of 8-bit pixels (1–4 channels), with an sRGB chunk. Fixed settings: the same pixels give
/// the same bytes. Throws Internal on a malformed image.
std::vector<uint8_t> encodePng(const Image&);

/// Baseline JPEG (4:2:0, optimised Huffman tables) of 1- or 3-channel 8-bit pixels; quality 1–100.
std::vector<uint8_t> encodeJpeg(const Image&, int quality);

}  // namespace vantage::engine
