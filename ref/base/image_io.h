// Photographs in and rendered images out, through OpenImageIO (any format it reads: PNG,
// BMP, JPEG, TIFF, EXR, ...).
//
// Colour space (one rule for the whole project): the light field is stored in the encoded
// space of the photographs, as the original LFM worked directly on photograph values.
// An 8-bit file's value k is the number k / 255 (to float rounding; round(v * 255) gives k back) (sRGB-encoded, nothing is linearized); a
// float file (EXR, float TIFF) is taken as already holding values in that same encoded space.
// Writing quantizes with round(clamp(v, 0, 1) * 255) for 8-bit formats; EXR and float TIFF
// keep the floats. The emulated scanner shades in linear radiance and encodes each pixel
// with the sRGB transfer function (IEC 61966-2-1) before quantizing, which is what a camera
// producing sRGB JPEGs/PNGs does, so its images are in the same space as real photographs.
//
// Rows: row 0 is the top row of the file (OpenImageIO's order, the calibration's v axis).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lfm {

struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;  // row-major, interleaved channels, row 0 = top
  float& at(int x, int y, int c) {
    return pixels[(static_cast<std::size_t>(y) * width + x) * channels + c];
  }
  float at(int x, int y, int c) const {
    return pixels[(static_cast<std::size_t>(y) * width + x) * channels + c];
  }
};

// 8-bit image (what the scanner writes; exact bytes).
struct ImageU8 {
  int width = 0, height = 0, channels = 0;
  std::vector<std::uint8_t> pixels;  // row-major, interleaved, row 0 = top
};

// The float value of an 8-bit value k as read_image gives it: k * kByteValueScale (float),
// OpenImageIO's conversion by the float reciprocal (not k / 255.0f, which differs for 126 of
// the 256 values; tests/capture_test.cpp compares all 256 with read_image).
inline constexpr float kByteValueScale = 1.0f / 255;

// Reads any format OpenImageIO reads; 8/16-bit integer formats are scaled to [0, 1], float
// formats are kept. Throws std::runtime_error naming the file. Non-finite float values are
// rejected (they would poison the factorization).
Image read_image(const std::string& path);

// Writes atomically (temporary name in the same folder, then rename). The format comes from
// the extension of `path`; .exr/.hdr/.tif/.tiff keep floats, every other format gets 8 bits.
void write_image(const std::string& path, const Image& image);
void write_image(const std::string& path, const ImageU8& image);
// The same from pixels held elsewhere (width * height * channels values, the layout of Image),
// without copying them: the bundle writer's atlases (ref/bundle/bundle.cpp), the largest
// images the project writes (74 MB of floats for the bunny's surface EXRs).
void write_image(const std::string& path, int width, int height, int channels, const float* pixels);
void write_image(const std::string& path, int width, int height, int channels, const std::uint8_t* pixels);

// An 8-bit PNG file's bytes, in memory, at deflate `level` (0-9); the bytes are a function of
// the pixels and the level for a given zlib (compressed atlases, ref/bundle/compress.h quant).
std::string png_bytes(int width, int height, int channels, const std::uint8_t* pixels, int level);

// sRGB transfer function (IEC 61966-2-1), linear [0, 1] -> encoded [0, 1], and its inverse.
double srgb_encode(double linear);
double srgb_decode(double encoded);
// Encodes and quantizes one linear value to 8 bits (clamped).
std::uint8_t linear_to_srgb8(double linear);

}  // namespace lfm
