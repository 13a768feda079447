// The one way lfm turns JSON into text: every file, report and --json line goes through
// json_text. JSON text is UTF-8 (RFC 8259), while a POSIX file name is any bytes: a mesh named
// with byte 0xff makes nlohmann's dump() throw type_error 316 ("invalid UTF-8 byte"), which
// would stop a library run or an explain page after all its work, with a message that names
// neither the file nor a remedy. Every name lfm writes into JSON is a label for a reader (a
// case, mesh, camera or folder name, a path given on the command line); no JSON lfm reads back
// uses one to open a file (atlases, meshes of derived cases and kit folders are lfm's own
// names). So a byte that is not UTF-8 is written as U+FFFD, the replacement character, at the
// writer, once, instead of validating names at each of the ways they come in (arguments,
// folder scans, case files) and refusing a user's file for its name. Valid UTF-8 is written
// byte for byte as dump() writes it, so no output changes.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace lfm {

// nlohmann::json::dump(indent) with invalid UTF-8 replaced by U+FFFD (indent -1: one line).
inline std::string json_text(const nlohmann::json& j, int indent = -1) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace lfm
