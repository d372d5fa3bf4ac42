#include "validation/campaign_run.h"

#include <tbb/global_control.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <opencv2/core.hpp>

#include "core/common/error.h"
#include "core/io/files.h"
#include "validation/campaign_report.h"
#include "validation/mpi_session.h"
#include "validation/plots.h"

namespace panoptes::validation {
namespace fs = std::filesystem;
namespace {

nlohmann::json ParseJson(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source, std::string("not JSON: ") + e.what());
  }
}

std::string ReadWhole(const fs::path& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  PANOPTES_INPUT_CHECK(in, path.string(), "missing: " << what);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

void CampaignDirectory::Prepare(const CampaignConfig& config, bool resume) const {
  const fs::path dir(dir_), cfg = dir / "campaign.json";
  const nlohmann::json resolved = config.ToJson();
  if (fs::exists(cfg)) {
    PANOPTES_INPUT_CHECK(resume, dir_, "holds a campaign already; pass --resume to continue it, or choose a new --out");
    const nlohmann::json old = ParseJson(ReadWhole(cfg, "campaign.json"), cfg.string());
    PANOPTES_INPUT_CHECK(old == resolved, dir_, "was started with another configuration (" << old.dump() << "); resume with the same one");
  } else {
    PANOPTES_INPUT_CHECK(!fs::exists(dir / "trials") || fs::is_empty(dir / "trials"), dir_,
                         "has trials but no campaign.json; choose a new --out");
    fs::create_directories(dir / "trials");
    io::WriteFileAtomically(cfg.string(), resolved.dump(2) + "\n");
  }
  // What a killed rank left half-written is redone.
  for (const auto& e : fs::directory_iterator(dir / "trials"))
    if (e.path().filename().string().rfind(".", 0) == 0) fs::remove(e.path());
}

std::string CampaignDirectory::TrialFile(int trial) const {
  char name[32];
  std::snprintf(name, sizeof name, "trial_%06d.json", trial);
  return (fs::path(dir_) / "trials" / name).string();
}

std::vector<int> CampaignDirectory::PendingTrials(int total) const {
  std::vector<int> todo;
  for (int t = 0; t < total; ++t)
    if (!fs::exists(TrialFile(t))) todo.push_back(t);
  return todo;
}

void CampaignDirectory::WriteTrial(int trial, const nlohmann::json& result) const {
  io::WriteFileAtomically(TrialFile(trial), result.dump() + "\n");
}

CampaignDirectory::Results CampaignDirectory::Assemble(const CampaignConfig& config) const {
  Results r;
  auto& trials = r.trials;
  std::string jsonl;
  for (int t = 0; t < config.TotalTrials(); ++t) {
    std::string line = ReadWhole(TrialFile(t), "the campaign did not finish this trial");
    while (!line.empty() && line.back() == '\n') line.pop_back();
    trials.push_back(ParseJson(line, TrialFile(t)));
    jsonl += line + "\n";
  }
  io::WriteFileAtomically((fs::path(dir_) / "trials.jsonl").string(), jsonl);
  r.summary = SummariseTrials(config, trials);
  io::WriteFileAtomically((fs::path(dir_) / "summary.json").string(), r.summary.dump(2) + "\n");
  return r;
}

CampaignConfig CampaignDirectory::ReadConfig() const {
  const fs::path cfg = fs::path(dir_) / "campaign.json";
  PANOPTES_INPUT_CHECK(fs::exists(cfg), dir_, "holds no campaign.json: not a campaign's folder");
  return ReadCampaignConfig(cfg.string());  // JSON is YAML: the same strict reader
}

std::vector<nlohmann::json> CampaignDirectory::ReadTrials() const {
  const fs::path path = fs::path(dir_) / "trials.jsonl";
  std::istringstream in(ReadWhole(path, "the campaign has not finished (its trials are assembled at the end)"));
  std::vector<nlohmann::json> trials;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (!line.empty()) trials.push_back(ParseJson(line, path.string() + ":" + std::to_string(line_no)));
  }
  return trials;
}

nlohmann::json CampaignDirectory::ReadSummary() const {
  const fs::path path = fs::path(dir_) / "summary.json";
  return ParseJson(ReadWhole(path, "the campaign has not finished"), path.string());
}

CampaignOutputs WriteCampaignOutputs(const CampaignDirectory& dir, const CampaignConfig& config, const nlohmann::json& summary,
                                     const std::vector<nlohmann::json>& trials, bool plots) {
  CampaignOutputs out;
  out.plots_skipped = plots ? plots::NoDisplayReason() : "not asked for (--no-plots)";
  if (out.plots_skipped.empty()) out.plots = PlotCampaign(config, summary, trials, (fs::path(dir.dir()) / "plots").string());
  WriteCampaignReport(config, summary, trials, out.plots, out.plots_skipped, (fs::path(dir.dir()) / "report.html").string());
  return out;
}

CampaignOutputs RebuildCampaignReport(const CampaignDirectory& dir, bool plots) {
  const CampaignConfig config = dir.ReadConfig();
  const auto trials = dir.ReadTrials();
  PANOPTES_INPUT_CHECK(int(trials.size()) == config.TotalTrials(), dir.dir() + "/trials.jsonl",
                       "holds " << trials.size() << " trials, the campaign has " << config.TotalTrials());
  return WriteCampaignOutputs(dir, config, dir.ReadSummary(), trials, plots);
}

std::optional<CampaignOutputs> RunCampaign(const CampaignConfig& config, const std::string& dir_path, const CampaignRunOptions& options) {
  MpiSession mpi;
  const CampaignDirectory dir(dir_path);
  // Rank 0 sets the folder up; a bad one ends every rank with its one-line error.
  if (mpi.rank() == 0) {
    try {
      config.Validate("campaign");
      dir.Prepare(config, options.resume);
    } catch (const InputError& e) {
      if (!mpi.active()) throw;
      mpi.Abort(e.what(), 2);
    } catch (const fs::filesystem_error& e) {
      if (!mpi.active()) throw;
      mpi.Abort(dir_path + ": " + e.code().message(), 2);
    } catch (const std::exception& e) {  // never unwind into MPI_Finalize while the others wait
      if (!mpi.active()) throw;
      mpi.Abort(std::string("campaign: ") + e.what(), 1);
    }
  }
  mpi.Barrier();
  const int total = config.TotalTrials();
  const std::vector<int> todo = dir.PendingTrials(total);
  if (mpi.rank() == 0) std::fprintf(stderr, "campaign: %d trials, %zu to run, %d rank(s)\n", total, todo.size(), mpi.size());

  // Threads per rank: the node's cores shared among its ranks.
  const int threads = options.threads ? options.threads : std::max(1, int(std::thread::hardware_concurrency()) / mpi.local_size());
  tbb::global_control tbb_threads(tbb::global_control::max_allowed_parallelism, size_t(threads));
  cv::setNumThreads(threads);

  const fs::path scratch = fs::path(dir_path) / ".scratch" / ("rank" + std::to_string(mpi.rank()));
  auto run = [&](int trial) {
    try {
      fs::create_directories(scratch);
      const auto j = RunTrial(config, trial, scratch.string());
      dir.WriteTrial(trial, j);
      fs::remove_all(scratch);
      std::fprintf(stderr, "campaign: trial %d done on rank %d%s\n", trial, mpi.rank(), j.contains("failed") ? " (failed)" : "");
    } catch (const std::exception& e) {
      mpi.Abort("campaign: trial " + std::to_string(trial) + ": " + e.what(), 1);
    }
  };
  std::atomic<size_t> next{0};
  if (mpi.rank() == 0) {
    std::thread dispatcher;
    if (mpi.size() > 1) dispatcher = std::thread([&] { mpi.Dispatch(todo, &next); });
    for (size_t i; (i = next++) < todo.size();) run(todo[i]);
    if (dispatcher.joinable()) dispatcher.join();
  } else {
    for (int t; (t = mpi.RequestTrial()) >= 0;) run(t);
  }
  mpi.Barrier();
  if (mpi.rank() != 0) return std::nullopt;
  try {
    const auto results = dir.Assemble(config);
    auto out = WriteCampaignOutputs(dir, config, results.summary, results.trials, options.plots);
    fs::remove_all(fs::path(dir_path) / ".scratch");
    return out;
  } catch (const InputError& e) {
    if (!mpi.active()) throw;
    mpi.Abort(e.what(), 2);
  } catch (const std::exception& e) {
    if (!mpi.active()) throw;
    mpi.Abort(std::string("campaign: ") + e.what(), 1);
  }
}

}  // namespace panoptes::validation
