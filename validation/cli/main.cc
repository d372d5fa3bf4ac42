// panoptes: the command-line front end of the testbed. Thin: every subcommand calls library code.
#include <execinfo.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "core/common/error.h"
#include "validation/cli/commands.h"

namespace {

// A crash (or an abort: a failed PANOPTES_CHECK, std::terminate) is a bug: leave a backtrace on stderr (addresses resolve with addr2line against the
// binary), then die of the same signal.
void PrintBacktraceAndDie(int sig) {
  static const char kMsg[] = "panoptes: internal error: fatal signal; backtrace:\n";
  (void)!write(STDERR_FILENO, kMsg, sizeof kMsg - 1);
  void* frames[64];
  const int n = backtrace(frames, 64);
  backtrace_symbols_fd(frames, n, STDERR_FILENO);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

// "A subcommand is required" after a word that names none (`panoptes lidar`): the word, where,
// and what is known there. Empty when the command line names no unknown subcommand.
std::string UnknownSubcommand(CLI::App& app, int argc, char** argv) {
  CLI::App* at = &app;
  std::string path = "panoptes";
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-' || at->get_subcommands([](CLI::App*) { return true; }).empty())
      return "";  // an option, or a leaf command's argument: CLI11's own message stands
    CLI::App* sub = nullptr;
    for (CLI::App* s : at->get_subcommands([](CLI::App*) { return true; }))
      if (s->get_name() == word) sub = s;
    if (!sub) {
      std::string known;
      for (CLI::App* s : at->get_subcommands([](CLI::App*) { return true; })) known += (known.empty() ? "" : ", ") + s->get_name();
      return "'" + word + "' is not a subcommand of " + path + " (known: " + known + ")";
    }
    at = sub, path += " " + word;
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(sig, PrintBacktraceAndDie);
  // A file-size limit (RLIMIT_FSIZE) makes write(2) fail with EFBIG, reported as a one-line
  // error naming the file, instead of killing the process mid-file.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"panoptes — simulation and validation testbed for distributed-aperture panoramic vision "
               "(multispectral cameras, IMU, range sensors). See README.md and docs/."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "panoptes 0.1.0");
#ifdef PANOPTES_WITH_SIM
  panoptes::cli::RegisterDemo(app);
  panoptes::cli::RegisterBounds(app);
  panoptes::cli::RegisterRender(app);
#endif
  panoptes::cli::RegisterCalibrate(app);
#ifdef PANOPTES_WITH_SIM
  panoptes::cli::RegisterGenerate(app);
#endif
  panoptes::cli::RegisterAllan(app);
  panoptes::cli::RegisterRig(app);
  panoptes::cli::RegisterPano(app);
  panoptes::cli::RegisterDataset(app);
  panoptes::cli::RegisterLidar(app);
  panoptes::cli::RegisterRecord(app);
  panoptes::cli::RegisterEmulate(app);
  panoptes::cli::RegisterLive(app);
#ifdef PANOPTES_WITH_SIM
  panoptes::cli::RegisterSimulate(app);
  panoptes::cli::RegisterCampaign(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // A usage error is bad input like any other: one line, exit code 2.
    std::string what = e.what();
    if (const std::string unknown = UnknownSubcommand(app, argc, argv); !unknown.empty()) what = unknown;
    for (char& c : what)
      if (c == '\n') c = ' ';
    std::fprintf(stderr, "panoptes: error: %s (see --help)\n", what.c_str());
    return 2;
  } catch (const panoptes::InputError& e) {
    std::fprintf(stderr, "panoptes: error: %s\n", e.what());
    return 2;
  } catch (const panoptes::NumericalError& e) {
    std::fprintf(stderr, "panoptes: error: numerical failure: %s\n", e.what());
    return 3;
  } catch (const std::filesystem::filesystem_error& e) {
    // An unwritable or full output folder: the system's failure, not the program's.
    const std::string path = e.path1().empty() ? std::string("filesystem") : e.path1().string();
    std::fprintf(stderr, "panoptes: error: %s: %s\n", path.c_str(), e.code().message().c_str());
    return 2;
  } catch (const cv::Exception& e) {
    // Bad input is turned into InputError where it is read; an OpenCV exception here is a bug.
    std::fprintf(stderr, "panoptes: internal error: OpenCV: %s (%s:%d)\n", e.err.c_str(), e.file.c_str(), e.line);
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "panoptes: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
