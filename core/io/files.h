// Writing output files with every failure reported: an unwritable folder or a full disk is an
// InputError naming the file and the system's reason (one line), never a silently short file.
#pragma once

#include <chrono>
#include <string>
#include <string_view>

namespace panoptes::io {

// Writes `bytes` to `path` (truncating), flushed and checked.
void WriteTextFile(const std::string& path, const std::string& bytes);

// Writes `bytes` to a temporary file beside `path`, then renames it over `path`: a reader sees
// the old file or the whole new one, never a part (campaign trials, reports).
void WriteFileAtomically(const std::string& path, const std::string& bytes);

// Creates the output folder `dir` (and its parents); InputError naming it when that fails.
void CreateOutputDirectory(const std::string& dir);

// An append-only file written in whole batches (a recording's data.csv): rows are buffered and
// each Flush() hands the batch to one write(2) loop, so after the process is killed the file
// ends at the last flushed batch (a kill inside the write(2) of a large batch can still leave a
// partial last row, which the reader refuses naming its line; nothing is fsync'ed, so a power
// cut keeps what the kernel had written). Append flushes by itself after `max_rows` rows, or at
// the first row that comes `max_age` after the oldest pending one. Every failure (a full disk, RLIMIT_FSIZE) is an
// InputError naming the file with the system's reason; a file that failed refuses more rows.
// Not thread-safe (the caller serialises).
class AppendFile {
 public:
  AppendFile(std::string path, const std::string& header_if_new, size_t max_rows = 256,
             std::chrono::milliseconds max_age = std::chrono::milliseconds(500));
  ~AppendFile();  // flushes; a failure there is printed, never thrown
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;
  void Append(std::string_view row);  // one or more whole lines, '\n'-terminated
  void Flush();
  const std::string& path() const { return path_; }

 private:
  std::string path_, buffer_;
  int fd_ = -1;
  size_t rows_ = 0, max_rows_;
  std::chrono::milliseconds max_age_;
  std::chrono::steady_clock::time_point oldest_;
  bool failed_ = false;
};

}  // namespace panoptes::io
