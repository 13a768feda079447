// The scans ParseSDF runs on an OFF or PLY file before CGAL reads it: limits before
// allocation. CGAL's readers size arrays from the counts a file claims before reading what they
// count: OFF's header counts (CGAL/IO/OFF.h: points.resize(size_of_vertices())), a binary OFF
// face's corner count and a PLY list's entry count (CGAL/IO/PLY/PLY_reader.h:
// m_buffer.resize(size)), where a negative signed count becomes 2^64 - 1; and a PLY element
// without properties is looped over as often as its count says, reading nothing. Each scan
// checks every count against the named maxima below and against the bytes of the file that
// must back it, and walks the data without allocating anything the file does not hold. A scan
// is at least as strict as CGAL: what it accepts, CGAL reads within those limits.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace lfm {

// The most vertices, and faces, a mesh file may claim: 2^26 (67 million, 2.6 times the
// largest scan in the Stanford repository, Lucy's 28 million vertices); the later stages hold
// several arrays of this length. Also the most items of any PLY element.
inline constexpr long long kMaxMeshElements = 1LL << 26;
// The most corners of one polygon: 2^20. A scanner's polygons are triangles and quads; this
// bounds one face's index list in OFF and PLY files.
inline constexpr long long kMaxFaceCorners = 1LL << 20;
// The most corners tinyobjloader keeps for an OBJ face: it stores the count in an unsigned
// char (tiny_obj_loader.h mesh_t::num_face_vertices), so a longer face would be misread.
inline constexpr std::size_t kMaxObjFaceCorners = 255;

// A number as the mesh scans read it: the whole token, an optional '+', std::from_chars.
bool parse_mesh_number(std::string_view token, double& value);
// The white-space separated tokens of a line.
std::vector<std::string_view> split_whitespace(std::string_view line);

// The first problem of a text OFF file, line by line, or none (it reads the file at `path`).
std::optional<std::string> text_off_problem(const std::string& path);
// Whether CGAL reads `bytes` as a binary OFF file: its header keyword is followed (after
// white space and '#' comments) by the word BINARY (CGAL/IO/OFF/File_header_OFF_impl.h).
bool is_binary_off(std::string_view bytes);
// The first problem of a binary OFF file's bytes, or none. Plain "OFF BINARY" only (CGAL's
// writer): big-endian int32 counts, float32 x y z per vertex, per face an int32 corner count
// and that many int32 indices.
std::optional<std::string> binary_off_problem(std::string_view bytes);
// The first problem of a PLY file's bytes (ASCII or binary, either byte order), or none.
std::optional<std::string> ply_problem(std::string_view bytes);

}  // namespace lfm
