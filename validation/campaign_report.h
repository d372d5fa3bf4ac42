// A campaign's plots (VTK: histograms of the headline metrics, each headline metric against the
// swept parameter with its 95 % band) and its self-contained report.html.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "validation/campaign.h"

namespace panoptes::validation {

// Writes the PNGs into `dir` and returns their paths (needs an X display: validation/plots.h).
std::vector<std::string> PlotCampaign(const CampaignConfig& config, const nlohmann::json& summary,
                                      const std::vector<nlohmann::json>& trials, const std::string& dir);

// The report: the configuration and version, per sweep value the headline metrics' aggregates
// against their bounds, the estimators' consistency, the failures, the plots embedded (or, where
// none were made, `plots_skipped`: why, and the command that adds them).
void WriteCampaignReport(const CampaignConfig& config, const nlohmann::json& summary, const std::vector<nlohmann::json>& trials,
                         const std::vector<std::string>& plot_files, const std::string& plots_skipped, const std::string& path);

}  // namespace panoptes::validation
