#include "ref/base/image_io.h"

#include "ref/base/files.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace lfm {
namespace {

std::string lower_ext(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

bool float_format(const std::string& path) {
  const std::string e = lower_ext(path);
  return e == ".exr" || e == ".hdr" || e == ".tif" || e == ".tiff";
}

// Writes pixels of `type` through OpenImageIO to a temporary name, then renames it.
void write_pixels(const std::string& path, int w, int h, int ch, OIIO::TypeDesc type,
                  const void* data) {
  const std::string ext = lower_ext(path);
  // The plugin is chosen from the target's extension; the temporary name has another one.
  auto out = OIIO::ImageOutput::create(ext.empty() ? path : ext.substr(1));
  if (!out)
    throw std::runtime_error("cannot write " + path + ": OpenImageIO has no writer for '" + ext +
                             "' (" + OIIO::geterror() + ")");
  OIIO::ImageSpec spec(w, h, ch, type);
  // PNG: fast deflate level; the bytes stay deterministic for a given zlib.
  spec.attribute("png:compressionLevel", 3);
  // OpenEXR (and TIFF) headers get the time of writing unless DateTime is set: an empty one
  // keeps the file a function of its pixels alone, so reruns give byte-identical files.
  if (float_format(path)) spec.attribute("DateTime", "");
  Temporary tmp(path);
  if (!out->open(tmp.path().string(), spec))
    throw std::runtime_error("cannot write " + path + ": " + out->geterror() +
                             " (does the folder exist and is it writable?)");
  if (!out->write_image(type, data) || !out->close())
    throw std::runtime_error("cannot write " + path + ": " + out->geterror());
  tmp.commit();
}

}  // namespace

std::string png_bytes(int w, int h, int ch, const std::uint8_t* pixels, int level) {
  std::vector<unsigned char> buffer;
  OIIO::Filesystem::IOVecOutput proxy(buffer);
  auto out = OIIO::ImageOutput::create("png");
  if (!out) throw std::runtime_error("png_bytes: OpenImageIO has no PNG writer (" + OIIO::geterror() + ")");
  OIIO::ImageSpec spec(w, h, ch, OIIO::TypeDesc::UINT8);
  spec.attribute("png:compressionLevel", level);
  if (!out->set_ioproxy(&proxy) || !out->open("memory.png", spec) ||
      !out->write_image(OIIO::TypeDesc::UINT8, pixels) || !out->close())
    throw std::runtime_error("png_bytes: " + out->geterror());
  return std::string(buffer.begin(), buffer.end());
}

double srgb_encode(double l) {
  if (!(l > 0)) return 0.0;
  if (l >= 1) return 1.0;
  return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}

double srgb_decode(double e) {
  if (!(e > 0)) return 0.0;
  if (e >= 1) return 1.0;
  return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
}

std::uint8_t linear_to_srgb8(double linear) {
  return static_cast<std::uint8_t>(std::lround(srgb_encode(linear) * 255.0));
}

Image read_image(const std::string& path) {
  if (!std::filesystem::exists(path)) throw std::runtime_error(path + ": image file does not exist");
  auto in = OIIO::ImageInput::open(path);
  if (!in)
    throw std::runtime_error(path + ": OpenImageIO cannot read it (" + OIIO::geterror() + ")");
  const OIIO::ImageSpec& spec = in->spec();
  Image img;
  img.width = spec.width;
  img.height = spec.height;
  img.channels = spec.nchannels;
  img.pixels.resize(static_cast<std::size_t>(img.width) * img.height * img.channels);
  // OpenImageIO converts integer formats to float by value / max (k / 255 for 8 bits).
  if (!in->read_image(0, 0, 0, img.channels, OIIO::TypeDesc::FLOAT, img.pixels.data())) {
    const std::string err = in->geterror();
    throw std::runtime_error(path + ": reading pixels failed (" + err + ")");
  }
  in->close();
  for (std::size_t i = 0; i < img.pixels.size(); ++i)
    if (!std::isfinite(img.pixels[i])) {
      const std::size_t p = i / img.channels;
      throw std::runtime_error(path + ": pixel (" + std::to_string(p % img.width) + ", " +
                               std::to_string(p / img.width) + ") channel " +
                               std::to_string(i % img.channels) + " is not a finite number");
    }
  return img;
}

void write_image(const std::string& path, int width, int height, int channels, const float* pixels) {
  const std::size_t n = static_cast<std::size_t>(width) * height * channels;
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(pixels[i])) throw std::runtime_error("cannot write " + path + ": image has NaN/Inf");
  if (float_format(path)) {
    write_pixels(path, width, height, channels, OIIO::TypeDesc::FLOAT, pixels);
    return;
  }
  ImageU8 q{width, height, channels, {}};
  q.pixels.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    q.pixels[i] = static_cast<std::uint8_t>(
        std::lround(std::clamp(static_cast<double>(pixels[i]), 0.0, 1.0) * 255.0));
  write_image(path, q);
}

void write_image(const std::string& path, int width, int height, int channels, const std::uint8_t* pixels) {
  if (float_format(path)) {
    const std::size_t n = static_cast<std::size_t>(width) * height * channels;
    std::vector<float> f(n);
    for (std::size_t i = 0; i < n; ++i) f[i] = pixels[i] / 255.0f;
    write_pixels(path, width, height, channels, OIIO::TypeDesc::FLOAT, f.data());
    return;
  }
  write_pixels(path, width, height, channels, OIIO::TypeDesc::UINT8, pixels);
}

void write_image(const std::string& path, const Image& image) {
  write_image(path, image.width, image.height, image.channels, image.pixels.data());
}

void write_image(const std::string& path, const ImageU8& image) {
  write_image(path, image.width, image.height, image.channels, image.pixels.data());
}

}  // namespace lfm
