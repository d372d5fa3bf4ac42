// `panoptes campaign`: Monte Carlo trials of the demo's stages (validation/campaign.h), alone or
// under `mpirun` / `srun`. Rank 0 hands trial indices out on request (dynamic scheduling: a
// rank asks for the next as soon as it finishes one) from a dispatcher thread and computes
// trials itself between; every rank writes each finished trial atomically to
// DIR/trials/trial_NNNNNN.json (temp file, rename; the directory is shared, as a cluster's is).
// At the end rank 0 assembles trials.jsonl in trial order, summary.json, the plots and
// report.html. --resume skips the trials whose files exist.
#include <mpi.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <thread>

#include <opencv2/core.hpp>

#include "core/io/files.h"
#include "validation/campaign.h"
#include "validation/campaign_report.h"
#include "validation/cli/commands.h"
#include "validation/plots.h"

namespace panoptes::cli {
namespace fs = std::filesystem;
namespace {

constexpr int kTagRequest = 1, kTagTrial = 2;

// MPI when a launcher started the process (mpirun, srun), else one process without MPI.
class MpiSession {
 public:
  MpiSession() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
      if (std::getenv(v)) active_ = true;
    if (!active_) return;
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    if (provided < MPI_THREAD_SERIALIZED) {
      std::fprintf(stderr, "panoptes: error: campaign: the MPI library does not provide MPI_THREAD_SERIALIZED\n");
      MPI_Abort(MPI_COMM_WORLD, 2);
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    MPI_Comm local;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &local);
    MPI_Comm_size(local, &local_size_);
    MPI_Comm_free(&local);
  }
  ~MpiSession() {
    if (active_) MPI_Finalize();
  }
  bool active() const { return active_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  int local_size() const { return local_size_; }
  // A barrier that sleeps while it waits (a blocking MPI call spins a core a working rank needs).
  void Barrier() const {
    if (!active_) return;
    MPI_Request r;
    MPI_Ibarrier(MPI_COMM_WORLD, &r);
    Wait(&r);
  }
  static void Wait(MPI_Request* r) {
    for (int done = 0;;) {
      MPI_Test(r, &done, MPI_STATUS_IGNORE);
      if (done) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  // A failure on one rank ends every rank (the others would wait forever).
  [[noreturn]] void Abort(const std::string& message, int code) const {
    std::fprintf(stderr, "panoptes: error: %s\n", message.c_str());
    if (active_) MPI_Abort(MPI_COMM_WORLD, code);
    std::exit(code);
  }

 private:
  bool active_ = false;
  int rank_ = 0, size_ = 1, local_size_ = 1;
};

fs::path TrialFile(const fs::path& dir, int trial) {
  char name[32];
  std::snprintf(name, sizeof name, "trial_%06d.json", trial);
  return dir / "trials" / name;
}

void WriteAtomically(const fs::path& path, const std::string& text) { io::WriteFileAtomically(path.string(), text); }

// Rank 0's dispatcher: answers every other rank's request with the next trial (-1: none left)
// until each has been told to stop.
void Dispatch(const std::vector<int>& todo, std::atomic<size_t>* next, int ranks) {
  int stopped = 0;
  while (stopped < ranks - 1) {
    int dummy = 0;
    MPI_Request r;
    MPI_Status st;
    MPI_Irecv(&dummy, 1, MPI_INT, MPI_ANY_SOURCE, kTagRequest, MPI_COMM_WORLD, &r);
    for (int done = 0; !done;) {
      MPI_Test(&r, &done, &st);
      if (!done) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const size_t i = (*next)++;
    const int trial = i < todo.size() ? todo[i] : -1;
    MPI_Send(&trial, 1, MPI_INT, st.MPI_SOURCE, kTagTrial, MPI_COMM_WORLD);
    if (trial < 0) ++stopped;
  }
}

int RequestTrial() {
  int dummy = 0, trial = -1;
  MPI_Send(&dummy, 1, MPI_INT, 0, kTagRequest, MPI_COMM_WORLD);
  MPI_Request r;
  MPI_Irecv(&trial, 1, MPI_INT, 0, kTagTrial, MPI_COMM_WORLD, &r);
  MpiSession::Wait(&r);
  return trial;
}

}  // namespace

void RegisterCampaign(CLI::App& app) {
  struct Opts {
    std::string config, out, stages;
    int trials = 0, threads = 0;
    std::optional<uint64_t> seed;  // 0 is a seed like any other
    bool quick = false, resume = false, no_plots = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "campaign",
      "Monte Carlo campaign: the demo's stages over many seeded trials, optionally swept over one parameter "
      "(docs/formats.md: campaign config). Runs alone or as `mpirun -n K panoptes campaign ...`; the results do not "
      "depend on the rank count. Writes DIR/trials.jsonl, DIR/summary.json, DIR/plots/*.png, DIR/report.html.");
  cmd->add_option("--config", o->config, "campaign config (YAML); the flags below override it")->check(CLI::ExistingFile);
  cmd->add_option("--stages", o->stages, "comma-separated stages: intrinsics, imu, rig, pano (default intrinsics,imu)");
  cmd->add_option("--trials", o->trials, "trials per sweep value (default 16)")->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", o->seed, "master seed (default 2019)");
  cmd->add_flag("--quick", o->quick, "the demo's quick scenario (fewer views, 1 h Allan record, 512x384 ROI)");
  cmd->add_option("--out", o->out, "output directory")->required();
  cmd->add_flag("--resume", o->resume, "continue the campaign in DIR: its finished trials are kept, the rest run");
  cmd->add_option("--threads", o->threads, "threads per rank (default: the node's cores over its ranks)")->check(CLI::Range(1, 1024));
  cmd->add_flag("--no-plots", o->no_plots, "skip the VTK plots (they need an X display: xvfb-run -a mpirun ...)");
  cmd->callback([o] {
    MpiSession mpi;
    validation::CampaignConfig c;
    try {
      if (!o->config.empty()) c = validation::ReadCampaignConfig(o->config);
      if (!o->stages.empty()) {
        c.stages.clear();
        std::stringstream ss(o->stages);
        for (std::string s; std::getline(ss, s, ',');) c.stages.push_back(s);
      }
      if (o->trials) c.trials = o->trials;
      if (o->seed) c.seed = *o->seed;
      if (o->quick) c.quick = true;
      c.Validate("campaign");
      if (!o->no_plots && mpi.rank() == 0) validation::plots::RequireDisplay();
    } catch (const InputError& e) {
      mpi.Abort(e.what(), 2);
    }
    const fs::path dir(o->out);
    const nlohmann::json resolved = c.ToJson();
    // Rank 0 sets the directory up; a campaign is never overwritten, only resumed.
    if (mpi.rank() == 0) {
      try {
        const fs::path cfg = dir / "campaign.json";
        if (fs::exists(cfg)) {
          PANOPTES_INPUT_CHECK(o->resume, dir.string(), "holds a campaign already; pass --resume to continue it, or choose a new --out");
          nlohmann::json old;
          try {
            old = nlohmann::json::parse(std::ifstream(cfg));
          } catch (const nlohmann::json::exception& e) {
            throw InputError(cfg.string(), std::string("not JSON: ") + e.what());
          }
          PANOPTES_INPUT_CHECK(old == resolved, dir.string(),
                               "was started with another configuration (" << old.dump() << "); resume with the same one");
        } else {
          PANOPTES_INPUT_CHECK(!fs::exists(dir / "trials") || fs::is_empty(dir / "trials"), dir.string(),
                               "has trials but no campaign.json; choose a new --out");
          fs::create_directories(dir / "trials");
          WriteAtomically(cfg, resolved.dump(2) + "\n");
        }
        // What a killed rank left half-written is redone.
        for (const auto& e : fs::directory_iterator(dir / "trials"))
          if (e.path().filename().string().rfind(".", 0) == 0) fs::remove(e.path());
      } catch (const InputError& e) {
        mpi.Abort(e.what(), 2);
      } catch (const fs::filesystem_error& e) {
        mpi.Abort(dir.string() + ": " + e.what(), 2);
      }
    }
    mpi.Barrier();
    const int total = c.TotalTrials();
    std::vector<int> todo;
    for (int t = 0; t < total; ++t)
      if (!fs::exists(TrialFile(dir, t))) todo.push_back(t);
    if (mpi.rank() == 0)
      std::fprintf(stderr, "campaign: %d trials, %zu to run, %d rank(s)\n", total, todo.size(), mpi.size());

    // Threads per rank: the node's cores shared among its ranks (results do not depend on it).
    const int threads = o->threads ? o->threads : std::max(1, int(std::thread::hardware_concurrency()) / mpi.local_size());
    tbb::global_control tbb_threads(tbb::global_control::max_allowed_parallelism, size_t(threads));
    cv::setNumThreads(threads);

    const fs::path scratch = dir / ".scratch" / ("rank" + std::to_string(mpi.rank()));
    auto run = [&](int trial) {
      try {
        fs::create_directories(scratch);
        const auto j = validation::RunTrial(c, trial, scratch.string());
        WriteAtomically(TrialFile(dir, trial), j.dump() + "\n");
        fs::remove_all(scratch);
        std::fprintf(stderr, "campaign: trial %d done on rank %d%s\n", trial, mpi.rank(), j.contains("failed") ? " (failed)" : "");
      } catch (const std::exception& e) {
        mpi.Abort("campaign: trial " + std::to_string(trial) + ": " + e.what(), 1);
      }
    };
    std::atomic<size_t> next{0};
    if (mpi.rank() == 0) {
      std::thread dispatcher;
      if (mpi.size() > 1) dispatcher = std::thread(Dispatch, std::cref(todo), &next, mpi.size());
      for (size_t i; (i = next++) < todo.size();) run(todo[i]);
      if (dispatcher.joinable()) dispatcher.join();
    } else {
      for (int t; (t = RequestTrial()) >= 0;) run(t);
    }
    mpi.Barrier();
    if (mpi.rank() != 0) return;

    try {
      std::vector<nlohmann::json> trials;
      std::string jsonl;
      for (int t = 0; t < total; ++t) {
        std::ifstream in(TrialFile(dir, t));
        PANOPTES_INPUT_CHECK(in, TrialFile(dir, t).string(), "missing: the campaign did not finish this trial");
        std::string line;
        std::getline(in, line);
        try {
          trials.push_back(nlohmann::json::parse(line));
        } catch (const nlohmann::json::exception& e) {
          throw InputError(TrialFile(dir, t).string(), std::string("not JSON: ") + e.what());
        }
        jsonl += line + "\n";
      }
      WriteAtomically(dir / "trials.jsonl", jsonl);
      const auto summary = validation::SummariseTrials(c, trials);
      WriteAtomically(dir / "summary.json", summary.dump(2) + "\n");
      std::vector<std::string> plot_files;
      if (!o->no_plots) plot_files = validation::PlotCampaign(c, summary, trials, (dir / "plots").string());
      validation::WriteCampaignReport(c, summary, trials, plot_files, (dir / "report.html").string());
      fs::remove_all(dir / ".scratch");
      std::printf("campaign finished: %d trials, %s/trials.jsonl, %s/summary.json, %s/report.html\n", total, o->out.c_str(),
                  o->out.c_str(), o->out.c_str());
    } catch (const InputError& e) {
      mpi.Abort(e.what(), 2);
    }
  });
}

}  // namespace panoptes::cli
