#include "validation/cli/progress.h"

#include <cstdio>
#include <unistd.h>

namespace panoptes::cli {

ProgressBar::ProgressBar(std::string label) : label_(std::move(label)), tty_(isatty(fileno(stderr))) {}

void ProgressBar::Update(int done, int total, const std::string& what) {
  const double f = total > 0 ? double(done) / total : 1.0;
  if (tty_) {
    constexpr int kWidth = 30;
    const int filled = int(f * kWidth);
    std::fprintf(stderr, "\r%s [%.*s%*s] %3d%% %-40.40s", label_.c_str(), filled,
                 "##############################", kWidth - filled, "", int(100 * f), what.c_str());
    std::fflush(stderr);
  } else if (int(f * 10) != last_decile_) {
    last_decile_ = int(f * 10);
    std::fprintf(stderr, "%s %3d%% %s\n", label_.c_str(), int(100 * f), what.c_str());
  }
}

void ProgressBar::Finish() {
  if (tty_) std::fprintf(stderr, "\n");
}

}  // namespace panoptes::cli
