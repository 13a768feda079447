// The exit statuses of every lfm command: one scheme, a verdict family (0, 1) and an error
// family (2, 3), documented once in ref/cli/README.md "Exit statuses". They live here, in the
// lowest layer, rather than in ref/cli/ because the layers below cli/ that judge (compare/'s
// verify, conform/'s kit check) state the status in the JSON and reports they write
// (`exit_code`), and a folder may include only the folders before it. ref/cli/command.h makes
// them lfm::cli's; no other file defines an exit status.
#pragma once

namespace lfm {

// 0: done; every check passed. A warning (verify's or a kit test's "warn": within twice the
// threshold on a few pixels) is printed and does not fail. Also --help and --version.
inline constexpr int kExitOk = 0;
// 1: a check ran and failed: verify's images differ beyond the tolerance or in size, conform
// check found a failed or missing test, golden --check found differences, glcheck fell below
// --min-identical, check found a broken invariant, bench raster found fused != plain.
inline constexpr int kExitFailure = 1;
// 2: usage error: unknown command or option, a missing or out-of-range value, contradictory
// options. Nothing was read or written.
inline constexpr int kExitUsage = 2;
// 3: error: the work could not be done: an input missing, unreadable or invalid, a write
// failed, out of memory.
inline constexpr int kExitError = 3;
// 128 + N: ended by signal N after removing the temporaries (raster/atomic_file.h); the
// shell's convention, not a value lfm returns itself.

}  // namespace lfm
