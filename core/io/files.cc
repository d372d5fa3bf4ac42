#include "core/io/files.h"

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

}  // namespace panoptes::io
