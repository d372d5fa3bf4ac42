#include "core/io/files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "core/common/error.h"

namespace panoptes::io {
namespace {

namespace fs = std::filesystem;

// fopen / fwrite / fflush / fclose with errno kept: ofstream loses the reason.
void WriteOrThrow(const std::string& path, const std::string& shown, const std::string& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  PANOPTES_INPUT_CHECK(f, shown, "cannot open for writing: " << std::strerror(errno));
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0;
  const int err = errno;
  const bool closed = std::fclose(f) == 0;
  PANOPTES_INPUT_CHECK(written && closed, shown, "cannot write: " << std::strerror(written ? errno : err));
}

}  // namespace

void WriteTextFile(const std::string& path, const std::string& bytes) { WriteOrThrow(path, path, bytes); }

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  const fs::path p(path);
  const fs::path tmp = p.parent_path() / ("." + p.filename().string() + ".tmp." + std::to_string(::getpid()));
  try {
    WriteOrThrow(tmp.string(), path, bytes);
  } catch (const InputError&) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, p, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw InputError(path, "cannot replace: " + ec.message());
  }
}

void CreateOutputDirectory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  PANOPTES_INPUT_CHECK(!ec, dir, "cannot create the output folder: " << ec.message());
  PANOPTES_INPUT_CHECK(fs::is_directory(dir, ec), dir, "is not a folder");
}

AppendFile::AppendFile(std::string path, const std::string& header_if_new, size_t max_rows, std::chrono::milliseconds max_age)
    : path_(std::move(path)), max_rows_(max_rows), max_age_(max_age) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  PANOPTES_INPUT_CHECK(fd_ >= 0, path_, "cannot open for appending: " << std::strerror(errno));
  if (::lseek(fd_, 0, SEEK_END) == 0 && !header_if_new.empty()) {
    buffer_ = header_if_new + "\n";
    try {
      Flush();
    } catch (...) {
      ::close(fd_);  // the destructor does not run for a constructor that throws
      throw;
    }
  }
}

AppendFile::~AppendFile() {
  try {
    Flush();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "panoptes: error: %s\n", e.what());
  }
  if (fd_ >= 0) ::close(fd_);
}

void AppendFile::Append(std::string_view row) {
  PANOPTES_INPUT_CHECK(!failed_, path_, "an earlier write failed; no more rows are taken");
  if (buffer_.empty()) oldest_ = std::chrono::steady_clock::now();
  buffer_.append(row);
  ++rows_;
  if (rows_ >= max_rows_ || std::chrono::steady_clock::now() - oldest_ >= max_age_) Flush();
}

void AppendFile::Flush() {
  size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      failed_ = true;
      const int err = n < 0 ? errno : ENOSPC;
      buffer_.clear();
      // A short batch would end inside a row: cut the file back to the last whole batch.
      if (done > 0) {
        const off_t end = ::lseek(fd_, 0, SEEK_END);
        if (end >= off_t(done) && ::ftruncate(fd_, end - off_t(done)) != 0) {}
      }
      throw InputError(path_, std::string("cannot write: ") + std::strerror(err));
    }
    done += size_t(n);
  }
  buffer_.clear();
  rows_ = 0;
}

}  // namespace panoptes::io
