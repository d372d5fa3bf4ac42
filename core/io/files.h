// Writing output files with every failure reported: an unwritable folder or a full disk is an
// InputError naming the file and the system's reason (one line), never a silently short file.
#pragma once

#include <string>

namespace panoptes::io {

// Writes `bytes` to `path` (truncating), flushed and checked.
void WriteTextFile(const std::string& path, const std::string& bytes);

// Writes `bytes` to a temporary file beside `path`, then renames it over `path`: a reader sees
// the old file or the whole new one, never a part (campaign trials, reports).
void WriteFileAtomically(const std::string& path, const std::string& bytes);

// Creates the output folder `dir` (and its parents); InputError naming it when that fails.
void CreateOutputDirectory(const std::string& dir);

}  // namespace panoptes::io
