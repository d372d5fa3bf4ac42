#include "validation/cli/progress.h"

#include <unistd.h>

#include <csignal>
#include <cstdio>

#include "validation/cli/commands.h"

namespace panoptes::cli {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int sig) {
  g_stop = true;
  std::signal(sig, SIG_DFL);
}
}  // namespace

std::atomic<bool>& StopOnFirstSignal() {
  g_stop = false;
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
  return g_stop;
}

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
