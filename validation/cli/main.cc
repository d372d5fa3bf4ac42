// panoptes: the command-line front end of the testbed. Thin: every subcommand calls library code.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "core/common/error.h"
#include "validation/cli/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"panoptes — simulation and validation testbed for distributed-aperture panoramic vision "
               "(multispectral cameras, IMU, range sensors). See README.md and docs/."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "panoptes 0.1.0");
  panoptes::cli::RegisterDemo(app);
  panoptes::cli::RegisterRender(app);
  panoptes::cli::RegisterCalibrate(app);
  panoptes::cli::RegisterGenerate(app);
  panoptes::cli::RegisterAllan(app);
  panoptes::cli::RegisterSimulate(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const panoptes::InputError& e) {
    std::fprintf(stderr, "panoptes: error: %s\n", e.what());
    return 2;
  } catch (const cv::Exception& e) {
    std::fprintf(stderr, "panoptes: error: OpenCV: %s\n", e.err.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "panoptes: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
