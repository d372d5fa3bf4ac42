// VTK plots under a virtual X server (run by ctest as plots_under_xvfb, through xvfb-run): many
// plots in a row, each a real PNG. Xvfb resets when its last client disconnects; a plot whose
// window connected during that reset was refused (the demo's rare SIGSEGV in XSync, and "bad X
// server connection" aborts), so a run of plots is the regression test of the held connection.
#include "validation/plots.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace panoptes::validation::plots {
namespace {

namespace fs = std::filesystem;

// The PNG's signature and its IHDR size.
bool IsPng(const std::string& path, int* w, int* h) {
  std::ifstream f(path, std::ios::binary);
  unsigned char b[24] = {};
  if (!f.read(reinterpret_cast<char*>(b), sizeof b)) return false;
  *w = (b[16] << 24) | (b[17] << 16) | (b[18] << 8) | b[19];
  *h = (b[20] << 24) | (b[21] << 16) | (b[22] << 8) | b[23];
  return b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G';
}

TEST(Plots, ManyPlotsInARowUnderXvfb) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (ctest runs this test as plots_under_xvfb)";
  const fs::path dir = fs::temp_directory_path() / ("panoptes_plots_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (int k = 0; k < 40; ++k) {
    const std::string png = (dir / ("p" + std::to_string(k) + ".png")).string();
    if (k % 2) Scatter(png, "scatter " + std::to_string(k), "x", "y", {{"s", {0, 1, 2}, {2, 1, 0}, {31, 119, 180}}});
    else Histogram(png, "histogram " + std::to_string(k), "x", {{"h", {0.1, 0.2, 0.2, 0.5, 0.9}, {}, {200, 60, 30}}}, 5);
    int w = 0, h = 0;
    ASSERT_TRUE(IsPng(png, &w, &h)) << png;
    EXPECT_EQ(w, 900) << png;
    EXPECT_EQ(h, 700) << png;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace panoptes::validation::plots
