// The fuzz targets: one per file format lfm reads, each feeding arbitrary bytes to the
// project's own reader of that format (no second parser), the way a command meets the file.
//
// What a target checks, for every input:
//  - the reader either returns or refuses with std::runtime_error, the refusal every reader
//    documents (ref/cli/README.md "Exit statuses": exit 3); any other exception (a JSON
//    library error, std::bad_alloc, std::length_error, std::out_of_range) escapes as a bug;
//  - a refusal names the file it read (the project's rule for bad input);
//  - what the reader accepts satisfies the reader's own promises (finite coordinates, indices
//    in range), checked by the target;
//  - under the libFuzzer build, AddressSanitizer and UndefinedBehaviorSanitizer turn a memory
//    error, an undefined operation or an allocation above libFuzzer's -malloc_limit_mb (a count
//    that sized a buffer before it was checked) into a finding.
// A target that finds a bug throws std::logic_error (or lets the reader's exception escape);
// ref/fuzz/main/fuzz_entry.cpp turns that into an abort, which libFuzzer and the replay keep.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace lfm::fuzz {

struct Target {
  const char* name;    // "mesh_obj": the program is lfm_fuzz_mesh_obj, its corpus ref/fuzz/corpus/mesh_obj
  const char* reader;  // the function the bytes reach, for the README's table
  void (*run)(const std::uint8_t* data, std::size_t size);
};

// Every target, in the README's order.
const std::vector<Target>& targets();
// The target named `name`, or nullptr.
const Target* find_target(std::string_view name);

// The check every parser target makes: runs `read`; a std::runtime_error naming `file` is the
// reader's refusal (returns false), one that does not name it is a finding (std::logic_error);
// any other exception escapes (a finding too). Returns true when `read` returned. With the
// environment variable LFM_FUZZ_VERBOSE set, each refusal is printed on stderr.
bool read_or_refuse(const std::string& file, const std::function<void()>& read);

// The folder a target writes its input into (a reader that takes a path reads it from there):
// <temporary directory>/lfm-fuzz-PID, made on first use with the fixture files the manifests
// name, removed when the process exits.
const std::filesystem::path& scratch_folder();

}  // namespace lfm::fuzz
