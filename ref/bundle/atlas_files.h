// The files of compressed atlases as bundle.cpp reads and writes them (implemented beside the
// encoders in compress.cpp, compress_vq.cpp and compress_pack.cpp, documented in compress.h): this header names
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
struct Bundle;
struct BundleCompression;
enum class AtlasFormat : std::uint8_t;  // bundle.h

// The atlas files' extension of a bundle compressed as `mode` (".png" uncompressed and for
// quant, ".ktx", ".vq", ".vqbc1") and the format its atlases are read as: the one mapping
// the reader (bundle.cpp) and compressed_layout (compress.cpp) share.
const char* atlas_extension(const std::string& mode);
AtlasFormat atlas_format(const std::string& mode);

std::string with_extension(const std::string& file, const char* ext);
std::string ktx_bc1_bytes(int width, int height, const std::vector<std::uint8_t>& blocks);
nlohmann::json compression_json(const BundleCompression& c);
BundleCompression read_compression_json(const nlohmann::json& j, const std::string& file);
void read_bc1_atlas(Atlas& a, const std::filesystem::path& path, const std::string& what);
void read_vq_atlas(Atlas& a, const std::filesystem::path& path, const std::string& what);
// Decodes every pack atlas of a bundle whose manifest is read (its layout known; each atlas's
// file bytes in Atlas::stored) into Atlas::rgb, `threads` at a time (compress_pack.cpp; the
// file: pack.h). Errors name `manifest` and the atlas file.
void unpack_bundle_atlases(Bundle& b, const std::string& manifest, int threads);

}  // namespace lfm
