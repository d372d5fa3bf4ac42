// Subcommands of the `panoptes` CLI. Each Register function adds one subcommand with its manual
// (--help, units in every option) and its callback; errors propagate as exceptions and main()
// turns them into one line and a non-zero exit.
#pragma once

#include <CLI/CLI.hpp>

namespace panoptes::cli {

void RegisterDemo(CLI::App& app);
void RegisterRender(CLI::App& app);
void RegisterCalibrate(CLI::App& app);
void RegisterGenerate(CLI::App& app);
void RegisterAllan(CLI::App& app);
void RegisterSimulate(CLI::App& app);

}  // namespace panoptes::cli
