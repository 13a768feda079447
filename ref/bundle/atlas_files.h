// The files of compressed atlases as bundle.cpp reads and writes them (implemented beside the
// encoders in compress.cpp and compress_vq.cpp, documented in compress.h): this header names
// Atlas and BundleCompression without including bundle.h, so that bundle.cpp uses them and
// no include cycle runs through compress.h, which builds on bundle.h.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

struct Atlas;
struct BundleCompression;

std::string with_extension(const std::string& file, const char* ext);
std::string ktx_bc1_bytes(int width, int height, const std::vector<std::uint8_t>& blocks);
nlohmann::json compression_json(const BundleCompression& c);
BundleCompression read_compression_json(const nlohmann::json& j, const std::string& file);
void read_bc1_atlas(Atlas& a, const std::filesystem::path& path, const std::string& what);
void read_vq_atlas(Atlas& a, const std::filesystem::path& path, const std::string& what);

}  // namespace lfm
