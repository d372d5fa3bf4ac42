// A one-line progress bar on stderr for long work (rendering many views). Draws only on a
// terminal; elsewhere prints a line per 10 %.
#pragma once

#include <string>

namespace panoptes::cli {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  void Update(int done, int total, const std::string& what);
  void Finish();

 private:
  std::string label_;
  bool tty_;
  int last_decile_ = -1;
};

}  // namespace panoptes::cli
