// The campaign engine (issues 10 and 21), under `panoptes campaign` (which only parses flags):
// trials handed out over MPI ranks when a launcher started the process (mpirun, srun; rank 0
// dispatches on request beside its own trials, validation/mpi_session.h), each finished trial
// written atomically by whichever rank ran it, --resume, and the assembly of the outputs. Every
// trial is computed without a display; plots are made where one exists, and otherwise later by
// `panoptes campaign report DIR` (RebuildCampaignReport) on any machine that has one.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "validation/campaign.h"

namespace panoptes::validation {

// A campaign's folder (docs/formats.md, "Campaign output"): campaign.json (the resolved config),
// trials/trial_NNNNNN.json (one line each, renamed into place), then trials.jsonl (in trial
// order), summary.json, plots/*.png and report.html. The folder may be shared by every node.
class CampaignDirectory {
 public:
  explicit CampaignDirectory(std::string dir) : dir_(std::move(dir)) {}
  const std::string& dir() const { return dir_; }

  // Sets the folder up for `config`: a new one gets campaign.json; one that holds a campaign is
  // only continued (`resume` and the same configuration), never overwritten. Temporary files a
  // killed rank left are removed (their trials run again). InputError naming the folder otherwise.
  void Prepare(const CampaignConfig& config, bool resume) const;
  std::string TrialFile(int trial) const;
  std::vector<int> PendingTrials(int total) const;  // the trials without a file, in order
  void WriteTrial(int trial, const nlohmann::json& result) const;
  // Every trial's file into trials.jsonl and their aggregates into summary.json (both renamed
  // into place); InputError naming a trial's file that is missing or not JSON.
  struct Results {
    std::vector<nlohmann::json> trials;  // in trial order
    nlohmann::json summary;              // SummariseTrials
  };
  Results Assemble(const CampaignConfig& config) const;

  // What a finished campaign left: campaign.json, trials.jsonl, summary.json. InputError naming
  // the file that is missing or malformed.
  CampaignConfig ReadConfig() const;
  std::vector<nlohmann::json> ReadTrials() const;
  nlohmann::json ReadSummary() const;

 private:
  std::string dir_;
};

struct CampaignOutputs {
  std::vector<std::string> plots;  // the PNGs made
  std::string plots_skipped;       // why none were made (no display, or not asked); empty when they were
};

// plots/*.png where `plots` is asked for and an X display exists (else the reason, which the
// report states with the command that adds them), and report.html.
CampaignOutputs WriteCampaignOutputs(const CampaignDirectory& dir, const CampaignConfig& config, const nlohmann::json& summary,
                                     const std::vector<nlohmann::json>& trials, bool plots);

// `campaign report DIR`: the outputs again from the folder's files alone (no trial is rerun).
CampaignOutputs RebuildCampaignReport(const CampaignDirectory& dir, bool plots);

struct CampaignRunOptions {
  bool resume = false;
  bool plots = true;  // where a display exists
  int threads = 0;    // per rank; 0: the node's cores over its ranks (results do not depend on it)
};

// Runs the campaign on this process and the ranks MPI gives it. A bad configuration or folder is
// an InputError on one process, and under MPI rank 0's one-line error then MPI_Abort across ranks
// (a config file the CLI reads before is refused by every rank alike); a trial that throws ends
// every rank (a failure a trial records as "failed" does not). Rank 0 returns the
// outputs; the other ranks nullopt once every trial is done.
std::optional<CampaignOutputs> RunCampaign(const CampaignConfig& config, const std::string& dir, const CampaignRunOptions& options);

}  // namespace panoptes::validation
