// The compact manifest's sidecar (manifest_arrays.h): the arrays out of the JSON and back.
#include "ref/bundle/manifest_arrays.h"

#include "ref/base/byte_order.h"
#include "ref/base/files.h"
#include "ref/base/json_text.h"
#include "ref/base/zlib_bytes.h"

#include <zlib.h>  // compressBound: the largest stream a file may hold

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <set>
#include <stdexcept>
#include <vector>

namespace lfm {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The arrays that move, each with its value type and shape: depth 1 (a number per row), 2
// (a row of `columns` numbers) or 3 (a row of groups of `columns` numbers). Only these: a
// sidecar cannot set any other field of the manifest.
struct ArrayField {
  const char* object;  // the manifest's object holding it
  const char* key;
  bool f64;            // doubles (positions, frames) or 32-bit integers
  int depth;
  int columns;         // depth 2 and 3: numbers per row or per group
  int max_groups;      // depth 3: groups per row at most (the slots)
};
constexpr std::array<ArrayField, 8> kFields = {{
    {"mesh", "vertices", true, 2, 3, 0},
    {"mesh", "triangles", false, 2, 3, 0},
    {"owners", "frames", true, 2, 9, 0},
    {"owners", "ranks", false, 1, 0, 0},
    {"view_maps", "resolutions", false, 1, 0, 0},
    {"view_maps", "tiles", false, 2, 2, 0},
    {"surface_maps", "triangle_size", false, 1, 0, 0},
    {"surface_maps", "blocks", false, 3, 2, 3},
}};
// A null row (depth 2) or group (depth 3): a rank-0 owner's tile or slot (bundle.h). Every
// number of it is this value, which no integer field of a manifest can hold.
constexpr std::int32_t kNull = std::numeric_limits<std::int32_t>::min();
// Rows per array and inflated bytes at most: limits checked before anything is allocated
// (a million-triangle mesh's arrays are about 100 MB).
constexpr long long kMaxRows = 1 << 24;
constexpr long long kMaxPlainBytes = 1LL << 30;
constexpr std::size_t kHeaderBytes = 16;  // magic, plain_bytes, payload_bytes
// zlib's level: the best (the arrays are written once, read often).
constexpr int kDeflateLevel = 9;

std::string field_name(const ArrayField& f) { return std::string(f.object) + "." + f.key; }

void put_value(std::string& out, const ArrayField& f, const json& v) {
  if (f.f64) {
    const double d = v.get<double>();
    std::uint64_t bits;
    std::memcpy(&bits, &d, 8);
    put_le32(out, static_cast<std::uint32_t>(bits & 0xffffffffu));
    put_le32(out, static_cast<std::uint32_t>(bits >> 32));
  } else {
    const long long x = v.get<long long>();
    if (x <= kNull || x > std::numeric_limits<std::int32_t>::max())
      throw std::logic_error("split_manifest_arrays: " + field_name(f) + " holds " + std::to_string(x) +
                             ", outside int32");
    put_le32(out, static_cast<std::uint32_t>(static_cast<std::int32_t>(x)));
  }
}

void put_numbers(std::string& out, const ArrayField& f, const json& row, int n) {
  if (row.is_null()) {
    if (f.f64) throw std::logic_error("split_manifest_arrays: a null row in " + field_name(f));
    for (int i = 0; i < n; ++i) put_le32(out, static_cast<std::uint32_t>(kNull));
    return;
  }
  if (!row.is_array() || static_cast<int>(row.size()) != n)
    throw std::logic_error("split_manifest_arrays: " + field_name(f) + " has a row of another size");
  for (const json& v : row) put_value(out, f, v);
}

std::int32_t get_i32(const std::string& s, std::size_t at) { return static_cast<std::int32_t>(get_le32(s, at)); }

}  // namespace

std::string split_manifest_arrays(json& m) {
  std::string plain;
  json fields = json::array();
  for (const ArrayField& f : kFields) {
    if (!m.contains(f.object) || !m[f.object].contains(f.key)) continue;
    json& holder = m[f.object];
    const json& a = holder.at(f.key);
    const long long rows = static_cast<long long>(a.size());
    int groups = 0;
    if (f.depth == 3)
      for (const json& r : a) groups = std::max(groups, static_cast<int>(r.size()));
    for (const json& r : a) {
      if (f.depth == 1) put_value(plain, f, r);
      else if (f.depth == 2) put_numbers(plain, f, r, f.columns);
      else {
        if (static_cast<int>(r.size()) != groups)
          throw std::logic_error("split_manifest_arrays: " + field_name(f) + " rows differ in size");
        for (const json& g : r) put_numbers(plain, f, g, f.columns);
      }
    }
    json shape = json::array({rows});
    if (f.depth == 3) shape.push_back(groups);
    if (f.depth >= 2) shape.push_back(f.columns);
    fields.push_back({{"field", field_name(f)}, {"type", f.f64 ? "f64" : "i32"}, {"shape", shape}});
    holder.erase(f.key);
  }
  const std::string packed = deflate_bytes(plain, kDeflateLevel, "split_manifest_arrays");
  std::string out(kManifestArraysMagic, 8);
  put_le32(out, static_cast<std::uint32_t>(plain.size()));
  put_le32(out, static_cast<std::uint32_t>(packed.size()));
  out += packed;
  m["arrays"] = {{"file", kManifestArraysFile}, {"fields", fields}};
  return out;
}

void join_manifest_arrays(json& m, const fs::path& dir, const std::string& manifest) {
  if (!m.is_object() || !m.contains("arrays")) return;
  auto fail = [&](const std::string& field, const std::string& what) {
    throw std::runtime_error(manifest + ": arrays" + (field.empty() ? "" : "." + field) + ": " + what);
  };
  const json& arr = m.at("arrays");
  if (!arr.is_object() || !arr.contains("file") || !arr.at("file").is_string()) fail("file", "expected a file name");
  const std::string file = arr.at("file").get<std::string>();
  if (file != kManifestArraysFile) fail("file", "'" + file + "': expected " + kManifestArraysFile);
  if (!arr.contains("fields") || !arr.at("fields").is_array() || arr.at("fields").size() > kFields.size())
    fail("fields", "expected an array of at most " + std::to_string(kFields.size()) + " fields");
  // Every field described and its bytes summed before the file is read.
  struct Described {
    const ArrayField* f;
    long long rows;
    int groups;
  };
  std::vector<Described> described;
  std::set<std::string> seen;
  long long plain_bytes = 0;
  for (std::size_t i = 0; i < arr.at("fields").size(); ++i) {
    const json& d = arr.at("fields")[i];
    const std::string where = "fields[" + std::to_string(i) + "]";
    if (!d.is_object() || !d.contains("field") || !d.at("field").is_string()) fail(where + ".field", "expected a string");
    const std::string name = d.at("field").get<std::string>();
    const ArrayField* f = nullptr;
    for (const ArrayField& k : kFields)
      if (field_name(k) == name) f = &k;
    if (!f) fail(where + ".field", "'" + name + "' is not an array a compact manifest moves");
    if (!seen.insert(name).second) fail(where + ".field", "'" + name + "' is described twice");
    if (!d.contains("type") || d.at("type") != (f->f64 ? "f64" : "i32"))
      fail(where + ".type", std::string("expected \"") + (f->f64 ? "f64" : "i32") + "\"");
    if (!d.contains("shape") || !d.at("shape").is_array() || static_cast<int>(d.at("shape").size()) != f->depth)
      fail(where + ".shape", "expected " + std::to_string(f->depth) + " sizes");
    const json& sh = d.at("shape");
    for (const json& n : sh)
      if (!n.is_number_integer()) fail(where + ".shape", "expected integers");
    const long long rows = sh[0].get<long long>();
    if (rows < 0 || rows > kMaxRows) fail(where + ".shape", std::to_string(rows) + " rows: at most " + std::to_string(kMaxRows));
    int groups = 1;
    if (f->depth == 3) {
      const long long g = sh[1].get<long long>();
      if (g < 1 || g > f->max_groups) fail(where + ".shape", "groups must be 1 to " + std::to_string(f->max_groups));
      groups = static_cast<int>(g);
    }
    if (f->depth >= 2 && sh[f->depth - 1].get<long long>() != f->columns)
      fail(where + ".shape", "expected " + std::to_string(f->columns) + " numbers per " + (f->depth == 3 ? "group" : "row"));
    const ArrayField* held = f;
    if (!m.contains(held->object) || !m.at(held->object).is_object())
      fail(where + ".field", std::string("the manifest has no object '") + held->object + "' to hold it");
    if (m.at(held->object).contains(held->key)) fail(where + ".field", "'" + name + "' is in the manifest too");
    plain_bytes += rows * groups * std::max(1, f->columns) * (f->f64 ? 8 : 4);
    described.push_back({f, rows, groups});
  }
  if (plain_bytes > kMaxPlainBytes) fail("fields", "describe " + std::to_string(plain_bytes) + " bytes, more than the limit");
  const std::string what = manifest + ": arrays.file (" + file + ")";
  const fs::path path = path_inside(dir, file, what);
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw std::runtime_error(what + ": cannot read it: " + ec.message());
  const std::uintmax_t most = kHeaderBytes + compressBound(static_cast<uLong>(plain_bytes));
  if (size > most)
    throw std::runtime_error(what + ": " + std::to_string(size) + " bytes, more than the described arrays can take (" +
                             std::to_string(most) + ")");
  const std::string bytes = read_file(path);
  if (bytes.size() < kHeaderBytes || bytes.compare(0, 8, kManifestArraysMagic, 8) != 0)
    throw std::runtime_error(what + ": magic: not a compact manifest's arrays (expected \"LFMARR1\")");
  if (get_le32(bytes, 8) != static_cast<std::uint64_t>(plain_bytes))
    throw std::runtime_error(what + ": plain_bytes: " + std::to_string(get_le32(bytes, 8)) + ", the manifest's fields describe " +
                             std::to_string(plain_bytes));
  const std::uint32_t payload = get_le32(bytes, 12);
  if (bytes.size() != kHeaderBytes + std::uint64_t(payload))
    throw std::runtime_error(what + ": payload_bytes: the header says " + std::to_string(payload) + " bytes follow it, the file has " +
                             std::to_string(bytes.size() - kHeaderBytes));
  std::string plain;
  if (!inflate_exact(std::string_view(bytes).substr(kHeaderBytes, payload), static_cast<std::size_t>(plain_bytes), plain))
    throw std::runtime_error(what + ": payload: not a zlib stream of exactly " + std::to_string(plain_bytes) + " bytes");
  std::size_t at = 0;
  auto value = [&](const ArrayField& f) -> json {
    if (f.f64) {
      const std::uint64_t bits = get_le32(plain, at) | (std::uint64_t(get_le32(plain, at + 4)) << 32);
      at += 8;
      double d;
      std::memcpy(&d, &bits, 8);
      return json(d);  // a non-finite value is refused by the field's reader, as in JSON
    }
    const std::int32_t x = get_i32(plain, at);
    at += 4;
    return json(x);
  };
  // A row or group of numbers; all kNull: null. Partly kNull: refused (no field holds it).
  auto numbers = [&](const ArrayField& f, const std::string& where) -> json {
    if (f.f64) {
      json r = json::array();
      for (int i = 0; i < f.columns; ++i) r.push_back(value(f));
      return r;
    }
    int nulls = 0;
    json r = json::array();
    for (int i = 0; i < f.columns; ++i) {
      r.push_back(value(f));
      nulls += r.back().get<long long>() == kNull;
    }
    if (nulls == f.columns) return json(nullptr);
    if (nulls > 0) fail(where, "a row partly null");
    return r;
  };
  for (const Described& d : described) {
    const ArrayField& f = *d.f;
    json a = json::array();
    const std::string where = field_name(f);
    for (long long i = 0; i < d.rows; ++i) {
      if (f.depth == 1) {
        a.push_back(value(f));
        if (!f.f64 && a.back().get<long long>() == kNull) fail(where, "a null number");
      } else if (f.depth == 2) {
        a.push_back(numbers(f, where));
      } else {
        json r = json::array();
        for (int g = 0; g < d.groups; ++g) r.push_back(numbers(f, where));
        a.push_back(r);
      }
    }
    m[f.object][f.key] = std::move(a);
  }
  m.erase("arrays");
}

std::string manifest_json_text(const fs::path& mpath) {
  const fs::path dir = mpath.parent_path();
  const std::string text = read_file(mpath);
  json m;
  try {
    m = json::parse(text);
  } catch (const std::exception& e) {
    throw std::runtime_error(mpath.string() + ": not valid JSON: " + e.what());
  }
  if (!m.is_object() || !m.contains("arrays")) return text;
  join_manifest_arrays(m, dir, mpath.string());
  return json_text(m, 1) + "\n";
}

}  // namespace lfm
