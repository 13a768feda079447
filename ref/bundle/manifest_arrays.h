// The compact manifest of a compressed bundle (version 3, `lfm compress --compact-manifest`):
// the per-vertex, per-owner and per-triangle arrays (mesh, frames, ranks, tiles, blocks) are
// most of a manifest's bytes as JSON text (the bunny's: 1.2 MB of its 1.3), and as much as a
// compressed bundle's atlases. They move into one deflated binary file beside the manifest,
// `manifest_arrays.bin`, which the manifest's `arrays` object names and describes (format:
// ref/bundle/README.md "Compact manifest"). A reader puts them back into the manifest's JSON
// before it reads any field, so every field is validated exactly as in a full manifest; the
// file is validated first (its name through path_inside, its size and the inflated size
// checked against the described arrays before anything is allocated).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace lfm {

struct Bundle;          // bundle.h
struct CompressOptions; // compress.h

// write_bundle (bundle.h) for a compressed bundle, with a compact manifest: the arrays in
// kManifestArraysFile, written before manifest.json (still written last).
void write_bundle_compact_manifest(const Bundle& b, const std::filesystem::path& dir, int threads,
                                   bool float_atlases = false);
// How `lfm process` writes its bundle: a compressed one with a compact manifest (the form
// `lfm compress` writes unless told --full-manifest), because the full JSON manifest (the
// bunny's 1.14 MB) outweighs the compressed atlases it describes; an uncompressed one, or any
// with `full_manifest` (CompressOptions::full_manifest, `lfm process --full-manifest`), as
// write_bundle does. `lfm golden` and the kit call write_bundle: their files keep the full form.
// Defined in compress.cpp.
void write_processed_bundle(const Bundle& b, const std::filesystem::path& dir, bool float_atlases, int threads,
                            bool full_manifest = false);

// The bytes write_bundle (compact false) or write_bundle_compact_manifest (true) writes for
// the manifest of `b` (manifest.json and, compact, manifest_arrays.bin), without writing: what
// `lfm sweep` counts for a compressed row. Float atlases are not counted (the manifest's
// `float_atlases` is false).
long long manifest_bytes_as_written(const Bundle& b, bool compact);

// What compress_bundle (compress.h) does to `b`'s manifest (the padded sizes, the atlas file
// names, the `compression` object) without coding an atlas: its atlases keep no texels. The
// manifest of the result is, byte for byte, the compressed bundle's
// (tests/compress_manifest_test.cpp), so `lfm sweep` counts a compressed row's manifest
// without compressing again. Defined in compress.cpp.
Bundle compressed_layout(const Bundle& b, const CompressOptions& options);

inline constexpr const char* kManifestArraysFile = "manifest_arrays.bin";
// The file's second form (column-major byte planes, narrow integers, deltas, derived frames;
// ref/bundle/README.md "Compact manifest"); the first form's magic is refused by name.
inline constexpr char kManifestArraysMagic[9] = "LFMARR2\n";
inline constexpr char kManifestArraysMagicV1[9] = "LFMARR1\n";

// Moves the arrays out of manifest `m` (a version-3 manifest as bundle.cpp builds it): `m`
// gets the `arrays` object instead; returns the sidecar file's bytes.
std::string split_manifest_arrays(nlohmann::json& m);

// The inverse: when `m` has an `arrays` object, reads the file it names inside bundle folder
// `dir`, validates it and puts the arrays back into `m` (the object removed). `manifest` names
// the manifest in errors (std::runtime_error naming the file and the field). A manifest
// without `arrays` is left as it is.
void join_manifest_arrays(nlohmann::json& m, const std::filesystem::path& dir, const std::string& manifest);

// A bundle's manifest (`manifest`: BUNDLE/manifest.json) as full JSON text: the file's own
// text, or, for a compact manifest, the text a full manifest of the bundle has (what `lfm
// view` embeds in its page).
std::string manifest_json_text(const std::filesystem::path& manifest);

}  // namespace lfm
