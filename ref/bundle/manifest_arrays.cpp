// The compact manifest's sidecar (manifest_arrays.h): the arrays out of the JSON and back.
#include "ref/bundle/manifest_arrays.h"

#include "ref/base/byte_order.h"
#include "ref/base/files.h"
#include "ref/base/json_text.h"
#include "ref/base/zlib_bytes.h"
#include "ref/bundle/owner_frames.h"
#include "ref/scene/frames.h"
#include "ref/scene/mesh.h"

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

// The arrays that move, each with its value kind and shape: depth 1 (a number per row), 2
// (a row of `columns` numbers) or 3 (a row of groups of `columns` numbers). Only these: a
// sidecar cannot set any other field of the manifest.
struct ArrayField {
  const char* object;  // the manifest's object holding it
  const char* key;
  bool f64;            // doubles (positions, frames) or integers
  int depth;
  int columns;         // depth 2 and 3: numbers per row or per group
  int max_groups;      // depth 3: groups per row at most (the slots)
  // Stored as differences down each column (a tile or block origin is its predecessor's plus
  // a block width, mostly): the writer's choice for these fields when they hold no null.
  bool delta;
};
constexpr std::array<ArrayField, 8> kFields = {{
    {"mesh", "vertices", true, 2, 3, 0, false},
    {"mesh", "triangles", false, 2, 3, 0, false},
    {"owners", "frames", true, 2, 9, 0, false},
    {"owners", "ranks", false, 1, 0, 0, false},
    {"view_maps", "resolutions", false, 1, 0, 0, false},
    {"view_maps", "tiles", false, 2, 2, 0, true},
    {"surface_maps", "triangle_size", false, 1, 0, 0, false},
    {"surface_maps", "blocks", false, 3, 2, 3, true},
}};
// Integer types of the stored numbers, narrowest first; each one's largest value codes a null
// row or group (a rank-0 owner's tile or slot, bundle.h), a value no field holds there.
struct IntType {
  const char* name;
  int bytes;
  long long min, null;  // the smallest value; the null code (every other value lies below it)
};
constexpr std::array<IntType, 3> kIntTypes = {{
    {"u8", 1, 0, 0xff},
    {"u16", 2, 0, 0xffff},
    {"i32", 4, std::numeric_limits<std::int32_t>::min() + 1LL, std::numeric_limits<std::int32_t>::min()},
}};
// The rule a derived array follows: owners.frames recomputed by GenVerInfo (ref/scene/frames.h)
// from the arrays mesh.vertices and mesh.triangles, as TileToImage stores them (tiling.cpp).
constexpr const char* kDerivedFrames = "GenVerInfo";
// Rows per array and inflated bytes at most: limits checked before anything is allocated
// (a million-triangle mesh's arrays are about 100 MB).
constexpr long long kMaxRows = 1 << 24;
constexpr long long kMaxPlainBytes = 1LL << 30;
constexpr std::size_t kHeaderBytes = 16;  // magic, plain_bytes, payload_bytes
// zlib's level: the best (the arrays are written once, read often).
constexpr int kDeflateLevel = 9;

std::string field_name(const ArrayField& f) { return std::string(f.object) + "." + f.key; }
int numbers_per_row(const ArrayField& f, int groups) { return f.depth == 1 ? 1 : f.columns * groups; }

std::uint64_t double_bits(double d) {
  std::uint64_t bits;
  std::memcpy(&bits, &d, 8);
  return bits;
}

// One array's numbers, row-major (doubles as their bits; integers, a null as `null_code`).
struct Numbers {
  std::vector<std::uint64_t> bits;  // f64
  std::vector<long long> ints;      // integers
  bool nulls = false;
};

void collect_row(Numbers& n, const ArrayField& f, const json& row, int count) {
  if (row.is_null()) {
    if (f.f64) throw std::logic_error("split_manifest_arrays: a null row in " + field_name(f));
    for (int i = 0; i < count; ++i) n.ints.push_back(std::numeric_limits<long long>::min());
    n.nulls = true;
    return;
  }
  if (!row.is_array() || static_cast<int>(row.size()) != count)
    throw std::logic_error("split_manifest_arrays: " + field_name(f) + " has a row of another size");
  for (const json& v : row) {
    if (f.f64) {
      n.bits.push_back(double_bits(v.get<double>()));
      continue;
    }
    const long long x = v.get<long long>();
    if (x < kIntTypes[2].min || x > std::numeric_limits<std::int32_t>::max())
      throw std::logic_error("split_manifest_arrays: " + field_name(f) + " holds " + std::to_string(x) +
                             ", outside the stored range");
    n.ints.push_back(x);
  }
}

// The frames TileToImage stores for `mesh` (owner_frames.h), as the bits of their doubles.
std::vector<std::uint64_t> derived_frame_bits(const Mesh& mesh, bool vertex_centred) {
  const std::size_t owners = vertex_centred ? mesh.vertices.size() : mesh.triangles.size();
  std::vector<std::uint64_t> out;
  out.reserve(owners * 9);
  const VertexFrames frames = GenVerInfo(mesh);
  for (std::size_t o = 0; o < owners; ++o) {
    const OwnerAxes f = owner_axes(frames, vertex_centred, o);
    for (const Eigen::Vector3d* a : {&f.x, &f.y, &f.z})
      for (int k = 0; k < 3; ++k) out.push_back(double_bits((*a)[k]));
  }
  return out;
}

// The mesh of manifest `m` (its vertices and triangles as JSON), each number checked: what
// a derived array is computed from. `fail(field, what)` throws.
template <class Fail>
Mesh manifest_mesh(const json& m, Fail fail) {
  Mesh mesh;
  const json& v = m.at("mesh").at("vertices");
  const json& t = m.at("mesh").at("triangles");
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_array() || v[i].size() != 3) fail("mesh.vertices", "row " + std::to_string(i) + ": expected 3 numbers");
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      if (!v[i][k].is_number() || !std::isfinite(v[i][k].get<double>()))
        fail("mesh.vertices", "row " + std::to_string(i) + ": expected finite numbers");
      p[k] = v[i][k].get<double>();
    }
    mesh.vertices.push_back(p);
  }
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!t[i].is_array() || t[i].size() != 3) fail("mesh.triangles", "row " + std::to_string(i) + ": expected 3 indices");
    std::array<int, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      if (!t[i][k].is_number_integer() || t[i][k].get<long long>() < 0 ||
          t[i][k].get<long long>() >= static_cast<long long>(v.size()))
        fail("mesh.triangles", "row " + std::to_string(i) + ": expected vertex indices below " + std::to_string(v.size()));
      tri[k] = t[i][k].get<int>();
    }
    mesh.triangles.push_back(tri);
  }
  return mesh;
}

// Whether manifest `m`'s owners.frames are exactly the frames GenVerInfo derives from its mesh
// (then they are not stored): compared bit for bit, so a reader recovers the same doubles.
bool frames_derivable(const json& m) {
  if (!m.contains("mesh") || !m["mesh"].contains("vertices") || !m["mesh"].contains("triangles") ||
      !m.contains("owners") || !m["owners"].contains("frames") || !m.contains("partition"))
    return false;
  const bool vc = m["partition"] == "vertex-centred";
  if (!vc && m["partition"] != "triangle-centred") return false;
  const Mesh mesh = manifest_mesh(m, [](const std::string& f, const std::string& w) -> void {
    throw std::logic_error("split_manifest_arrays: " + f + ": " + w);
  });
  const std::vector<std::uint64_t> want = derived_frame_bits(mesh, vc);
  Numbers n;
  for (const json& r : m["owners"]["frames"]) collect_row(n, kFields[2], r, 9);
  return n.bits == want;
}

// Appends `values` (column-major already) as byte planes: plane b holds byte b of each value.
void put_planes(std::string& out, const std::vector<std::uint64_t>& values, int bytes) {
  for (int b = 0; b < bytes; ++b)
    for (std::uint64_t v : values) out.push_back(static_cast<char>((v >> (8 * b)) & 0xff));
}

}  // namespace

std::string split_manifest_arrays(json& m) {
  std::string plain;
  json fields = json::array();
  const bool derive_frames = frames_derivable(m);
  for (const ArrayField& f : kFields) {
    if (!m.contains(f.object) || !m[f.object].contains(f.key)) continue;
    json& holder = m[f.object];
    const json& a = holder.at(f.key);
    const long long rows = static_cast<long long>(a.size());
    int groups = 1;
    if (f.depth == 3) {
      groups = 0;
      for (const json& r : a) groups = std::max(groups, static_cast<int>(r.size()));
    }
    const int per_row = numbers_per_row(f, groups);
    Numbers n;
    for (const json& r : a) {
      if (f.depth <= 2) {
        if (f.depth == 1 && r.is_null()) throw std::logic_error("split_manifest_arrays: a null number in " + field_name(f));
        collect_row(n, f, f.depth == 1 ? json::array({r}) : r, f.depth == 1 ? 1 : f.columns);
      } else {
        if (static_cast<int>(r.size()) != groups)
          throw std::logic_error("split_manifest_arrays: " + field_name(f) + " rows differ in size");
        for (const json& g : r) collect_row(n, f, g, f.columns);
      }
    }
    json shape = json::array({rows});
    if (f.depth == 3) shape.push_back(groups);
    if (f.depth >= 2) shape.push_back(f.columns);
    json d = {{"field", field_name(f)}, {"shape", shape}};
    // Column-major values, each column split into byte planes: the numbers of a column are
    // alike (a coordinate, an index, an origin), so their high bytes repeat and deflate well.
    std::vector<std::uint64_t> cols(static_cast<std::size_t>(rows) * per_row);
    int bytes = 8;
    if (f.f64) {
      d["type"] = "f64";
      if (f.key == std::string("frames") && derive_frames) {
        d["derived"] = kDerivedFrames;
        cols.clear();
      } else {
        for (long long r = 0; r < rows; ++r)
          for (int c = 0; c < per_row; ++c) cols[c * rows + r] = n.bits[r * per_row + c];
      }
    } else {
      long long lo = 0, hi = 0;
      for (long long x : n.ints)
        if (x != std::numeric_limits<long long>::min()) lo = std::min(lo, x), hi = std::max(hi, x);
      // The narrowest unsigned type below whose null code every value lies, else i32.
      const IntType* t = &kIntTypes[2];
      for (int k = 1; k >= 0; --k)
        if (lo >= kIntTypes[k].min && hi < kIntTypes[k].null) t = &kIntTypes[k];
      bytes = t->bytes;
      const bool delta = f.delta && !n.nulls;
      d["type"] = t->name;
      if (delta) d["delta"] = true;
      const std::uint64_t mask = bytes == 8 ? ~0ull : (1ull << (8 * bytes)) - 1;
      for (int c = 0; c < per_row; ++c) {
        long long prev = 0;
        for (long long r = 0; r < rows; ++r) {
          const long long x = n.ints[r * per_row + c];
          const long long v = x == std::numeric_limits<long long>::min() ? t->null : x;
          cols[c * rows + r] = static_cast<std::uint64_t>(delta ? v - prev : v) & mask;
          prev = v;
        }
      }
    }
    put_planes(plain, cols, bytes);
    fields.push_back(d);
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
    const IntType* type;  // integers: the stored type
    bool delta, derived;
  };
  std::vector<Described> described;
  std::set<std::string> seen;
  long long plain_bytes = 0;
  int derived_at = -1;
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
    for (const auto& [key, value] : d.items())
      if (key != "field" && key != "type" && key != "shape" && key != "delta" && key != "derived")
        fail(where + "." + key, "not a field of an array's description");
    const IntType* type = nullptr;
    if (!d.contains("type") || !d.at("type").is_string()) fail(where + ".type", "expected a string");
    const std::string tname = d.at("type").get<std::string>();
    if (f->f64) {
      if (tname != "f64") fail(where + ".type", "expected \"f64\"");
    } else {
      for (const IntType& k : kIntTypes)
        if (tname == k.name) type = &k;
      if (!type) fail(where + ".type", "'" + tname + "': expected \"u8\", \"u16\" or \"i32\"");
    }
    const bool delta = d.contains("delta");
    if (delta && (f->f64 || d.at("delta") != true)) fail(where + ".delta", "only true, and only for integers");
    const bool derived = d.contains("derived");
    if (derived) {
      if (name != "owners.frames" || d.at("derived") != kDerivedFrames)
        fail(where + ".derived", std::string("only owners.frames, as \"") + kDerivedFrames + "\"");
      derived_at = static_cast<int>(i);
    }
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
    if (!m.contains(f->object) || !m.at(f->object).is_object())
      fail(where + ".field", std::string("the manifest has no object '") + f->object + "' to hold it");
    if (m.at(f->object).contains(f->key)) fail(where + ".field", "'" + name + "' is in the manifest too");
    if (!derived) plain_bytes += rows * numbers_per_row(*f, groups) * (f->f64 ? 8 : type->bytes);
    described.push_back({f, rows, groups, type, delta, derived});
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
  if (bytes.size() >= 8 && bytes.compare(0, 8, kManifestArraysMagicV1, 8) == 0)
    throw std::runtime_error(what + ": magic: \"LFMARR1\", the first compact form, which this reader does not read: "
                             "write the bundle again (lfm compress)");
  if (bytes.size() < kHeaderBytes || bytes.compare(0, 8, kManifestArraysMagic, 8) != 0)
    throw std::runtime_error(what + ": magic: not a compact manifest's arrays (expected \"LFMARR2\")");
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
  for (const Described& d : described) {
    const ArrayField& f = *d.f;
    if (d.derived) continue;
    const std::string where = field_name(f);
    const int per_row = numbers_per_row(f, d.groups);
    const int nbytes = f.f64 ? 8 : d.type->bytes;
    const std::size_t count = static_cast<std::size_t>(d.rows) * per_row;
    // Byte planes back to column-major values, then row-major numbers.
    std::vector<std::uint64_t> cols(count, 0);
    for (int b = 0; b < nbytes; ++b)
      for (std::size_t i = 0; i < count; ++i) cols[i] |= std::uint64_t(static_cast<unsigned char>(plain[at++])) << (8 * b);
    const std::uint64_t mask = nbytes == 8 ? ~0ull : (1ull << (8 * nbytes)) - 1;
    auto number = [&](long long r, int c) -> json {
      if (f.f64) {
        double x;
        const std::uint64_t bits = cols[c * d.rows + r];
        std::memcpy(&x, &bits, 8);
        return json(x);  // a non-finite value is refused by the field's reader, as in JSON
      }
      return json(nullptr);  // integers: below
    };
    std::vector<long long> ints;
    if (!f.f64) {
      ints.resize(count);
      for (int c = 0; c < per_row; ++c) {
        std::uint64_t acc = 0;
        for (long long r = 0; r < d.rows; ++r) {
          const std::uint64_t v = cols[c * d.rows + r];
          acc = d.delta ? (acc + v) & mask : v;
          // Sign-extended from the stored width (only i32 holds negative numbers).
          long long x = static_cast<long long>(acc);
          if (nbytes == 4) x = static_cast<std::int32_t>(static_cast<std::uint32_t>(acc));
          ints[r * per_row + c] = x;
        }
      }
    }
    // A row or group of numbers; all null codes: null. Partly null: refused (no field holds it).
    auto numbers = [&](long long r, int first, const std::string& w) -> json {
      json out = json::array();
      int nulls = 0;
      for (int c = first; c < first + f.columns; ++c) {
        if (f.f64) {
          out.push_back(number(r, c));
          continue;
        }
        const long long x = ints[r * per_row + c];
        nulls += x == d.type->null;
        out.push_back(x);
      }
      if (nulls == f.columns) return json(nullptr);
      if (nulls > 0) fail(w, "a row partly null");
      return out;
    };
    json a = json::array();
    for (long long r = 0; r < d.rows; ++r) {
      if (f.depth == 1) {
        if (f.f64) a.push_back(number(r, 0));
        else {
          if (ints[r] == d.type->null) fail(where, "a null number");
          a.push_back(ints[r]);
        }
      } else if (f.depth == 2) {
        a.push_back(numbers(r, 0, where));
      } else {
        json row = json::array();
        for (int g = 0; g < d.groups; ++g) row.push_back(numbers(r, g * f.columns, where));
        a.push_back(row);
      }
    }
    m[f.object][f.key] = std::move(a);
  }
  if (derived_at >= 0) {
    // owners.frames from the mesh (its arrays or its JSON), for the partition's owners.
    const std::string where = "fields[" + std::to_string(derived_at) + "].derived";
    if (!m.contains("mesh") || !m.at("mesh").is_object() || !m.at("mesh").contains("vertices") || !m.at("mesh").at("vertices").is_array() ||
        !m.at("mesh").contains("triangles") || !m.at("mesh").at("triangles").is_array())
      fail(where, "owners.frames derived from a manifest without mesh.vertices and mesh.triangles");
    if (!m.contains("partition") || (m.at("partition") != "vertex-centred" && m.at("partition") != "triangle-centred"))
      fail(where, "owners.frames derived for an unknown partition");
    const bool vc = m.at("partition") == "vertex-centred";
    const Mesh mesh = manifest_mesh(m, [&](const std::string& f, const std::string& w) { fail(where, f + ": " + w); });
    const std::vector<std::uint64_t> bits = derived_frame_bits(mesh, vc);
    const long long rows = described[derived_at].rows;
    if (static_cast<long long>(bits.size()) != rows * 9)
      fail(where, std::to_string(rows) + " frames described, the mesh has " + std::to_string(bits.size() / 9) +
                      (vc ? " vertices" : " triangles"));
    json a = json::array();
    for (long long r = 0; r < rows; ++r) {
      json row = json::array();
      for (int c = 0; c < 9; ++c) {
        double x;
        std::memcpy(&x, &bits[r * 9 + c], 8);
        row.push_back(x);
      }
      a.push_back(row);
    }
    m["owners"]["frames"] = std::move(a);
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
