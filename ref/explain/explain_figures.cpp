// `lfm explain`: the PNG pictures, each made from a stage's numbers at its natural size.
#include "ref/resampling/resampling.h"
#include "ref/resampling/view_resampling.h"
#include "ref/explain/explain_steps.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace lfm {

namespace {

std::uint8_t byte_of(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255)); }

ImageU8 blank(int w, int h, int channels, std::uint8_t fill = 0) {
  ImageU8 img{w, h, channels, {}};
  img.pixels.assign(static_cast<std::size_t>(w) * h * channels, fill);
  return img;
}

}  // namespace

PictureFile Pictures::add(const std::string& name, const ImageU8& image) {
  const std::string folder = sub_.empty() ? std::string("img") : "img/" + sub_;
  const std::string file = folder + "/" + name + ".png";
  std::filesystem::create_directories(dir_ / folder);
  write_image((dir_ / file).string(), image);
  ++count_;
  return {file, image.width, image.height};
}

ImageU8 crop_picture(const ImageU8& image, const std::array<int, 4>& r) {
  ImageU8 out = blank(r[2], r[3], image.channels);
  for (int y = 0; y < r[3]; ++y)
    std::copy_n(image.pixels.begin() + (static_cast<std::size_t>(r[1] + y) * image.width + r[0]) * image.channels,
                static_cast<std::size_t>(r[2]) * image.channels,
                out.pixels.begin() + static_cast<std::size_t>(y) * r[2] * image.channels);
  return out;
}

ImageU8 texture_picture(const float* rgb, int S, double gain) {
  ImageU8 img = blank(S, S, 4);
  for (int j = 0; j < S; ++j)
    for (int i = 0; i + j <= S - 1; ++i) {
      const int k = texel_index(i, j, S);
      std::uint8_t* p = &img.pixels[(static_cast<std::size_t>(S - 1 - j) * S + i) * 4];
      for (int c = 0; c < 3; ++c) p[c] = byte_of(gain * rgb[3 * k + c]);
      p[3] = 255;
    }
  return img;
}

ImageU8 signed_texture_picture(const std::vector<std::array<double, 3>>& v, int S, double scale,
                               bool non_negative) {
  ImageU8 img = blank(S, S, 4);
  const double s = scale > 0 ? scale : 1;
  for (int j = 0; j < S; ++j)
    for (int i = 0; i + j <= S - 1; ++i) {
      const int k = texel_index(i, j, S);
      std::uint8_t* p = &img.pixels[(static_cast<std::size_t>(S - 1 - j) * S + i) * 4];
      for (int c = 0; c < 3; ++c)
        p[c] = non_negative ? byte_of(v[k][c] / s) : byte_of(0.5 + 0.5 * v[k][c] / s);
      p[3] = 255;
    }
  return img;
}

ImageU8 grid_picture(const std::vector<std::array<double, 3>>& v, int N, double scale, bool signed_values) {
  ImageU8 img = blank(N, N, 3, 24);
  const std::vector<int> cells = used_view_cells(N);
  const double s = scale > 0 ? scale : 1;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const int i = cells[k] % N, j = cells[k] / N;
    std::uint8_t* p = &img.pixels[(static_cast<std::size_t>(N - 1 - j) * N + i) * 3];
    for (int c = 0; c < 3; ++c) p[c] = signed_values ? byte_of(0.5 + 0.5 * v[k][c] / s) : byte_of(v[k][c] / s);
  }
  return img;
}

ImageU8 matrix_picture(const LightFieldMatrix& m, double gain) {
  const int R = static_cast<int>(m.row_count()), C = static_cast<int>(m.column_count());
  ImageU8 img = blank(C, R, 3);
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c)
      for (int ch = 0; ch < 3; ++ch)
        img.pixels[(static_cast<std::size_t>(r) * C + c) * 3 + ch] = byte_of(gain * m.channel[ch](r, c));
  return img;
}

ImageU8 hat_picture(int corner, int S) {
  std::vector<float> rgb(static_cast<std::size_t>(texel_count(S)) * 3);
  for (int j = 0; j < S; ++j)
    for (int i = 0; i + j <= S - 1; ++i) {
      const double w = texel_hat_weights(i, j, S)[corner];
      for (int c = 0; c < 3; ++c) rgb[3 * texel_index(i, j, S) + c] = static_cast<float>(w);
    }
  return texture_picture(rgb.data(), S);
}

ImageU8 difference_picture(const ImageU8& a, const ImageU8& b, int gain) {
  ImageU8 out = blank(a.width, a.height, 3);
  for (std::size_t p = 0; p < static_cast<std::size_t>(a.width) * a.height; ++p)
    for (int c = 0; c < 3; ++c)
      out.pixels[3 * p + c] = static_cast<std::uint8_t>(
          std::min(255, gain * std::abs(int(a.pixels[p * a.channels + c]) - int(b.pixels[p * b.channels + c]))));
  return out;
}

ImageU8 dim_outside(const ImageU8& image, const std::vector<std::uint8_t>& mask) {
  ImageU8 out = image;
  for (std::size_t p = 0; p < mask.size(); ++p)
    if (!mask[p])
      for (int c = 0; c < image.channels; ++c) out.pixels[p * image.channels + c] /= 4;
  return out;
}

std::string num(double x, int digits) {
  if (!std::isfinite(x)) return x > 0 ? "inf" : (x < 0 ? "-inf" : "nan");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  std::string s = buf;
  if (s == "-0") s = "0";
  return s;
}

}  // namespace lfm

namespace lfm {

std::string img_html(const PictureFile& p, double scale, const std::string& alt, const std::string& attrs,
                     const std::string& extra_class) {
  const int w = static_cast<int>(std::lround(p.width * scale)), h = static_cast<int>(std::lround(p.height * scale));
  return "<img class=\"px" + (extra_class.empty() ? "" : " " + extra_class) + "\" src=\"" + p.file + "\" width=\"" + std::to_string(w) + "\" height=\"" + std::to_string(h) +
         "\" alt=\"" + html_escape(alt) + "\"" + (attrs.empty() ? "" : " " + attrs) + ">";
}

std::string figure_html(const std::string& content, const std::string& caption, const std::string& stage,
                        const std::string& attrs) {
  return "<figure" + (attrs.empty() ? std::string() : " " + attrs) + ">" + content + "<figcaption>" + caption +
         (stage.empty() ? "" : "<span class=\"stage\">" + stage + "</span>") + "</figcaption></figure>";
}

}  // namespace lfm
