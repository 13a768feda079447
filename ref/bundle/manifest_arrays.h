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

struct Bundle;  // bundle.h

// write_bundle (bundle.h) for a compressed bundle, with a compact manifest: the arrays in
// kManifestArraysFile, written before manifest.json (still written last). No float atlases.
void write_bundle_compact_manifest(const Bundle& b, const std::filesystem::path& dir, int threads);

inline constexpr const char* kManifestArraysFile = "manifest_arrays.bin";
inline constexpr char kManifestArraysMagic[9] = "LFMARR1\n";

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
