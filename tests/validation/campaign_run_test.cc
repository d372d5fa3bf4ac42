// The campaign engine (validation/campaign_run.h) in one process: the folder's rules (a
// campaign is never overwritten, only resumed with the same configuration; half-written files a
// killed rank left are removed), the assembly (trials in order, a missing or corrupt trial named),
// a resumed run that reruns only the missing trial and ends byte for byte as the first, and the
// report rebuilt from the folder alone as the run wrote it.
#include "validation/campaign_run.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/common/error.h"

#include "tests/common/test_files.h"

namespace panoptes::validation {
namespace {

namespace fs = std::filesystem;



fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  return dir;
}

CampaignConfig ImuConfig(int trials) {
  CampaignConfig c;
  c.stages = {"imu"};
  c.trials = trials;
  c.quick = true;
  c.parameters["allan_hours"] = "0.25";
  return c;
}

TEST(CampaignDirectory, NeverOverwrittenOnlyResumedWithTheSameConfiguration) {
  const fs::path dir = Scratch("panoptes_campaign_dir");
  const CampaignDirectory d(dir.string());
  const auto c = ImuConfig(3);
  d.Prepare(c, false);
  EXPECT_EQ(nlohmann::json::parse(testing::FileBytes((dir / "campaign.json").string())), c.ToJson());
  EXPECT_EQ(d.PendingTrials(3), (std::vector<int>{0, 1, 2}));
  d.WriteTrial(1, {{"trial", 1}});
  EXPECT_EQ(d.PendingTrials(3), (std::vector<int>{0, 2}));
  EXPECT_NE(testing::InputErrorOf([&] { d.Prepare(c, false); }).find("holds a campaign already"), std::string::npos);
  auto other = c;
  other.trials = 4;
  EXPECT_NE(testing::InputErrorOf([&] { d.Prepare(other, true); }).find("another configuration"), std::string::npos);
  std::ofstream(dir / "trials" / ".trial_000002.json.tmp") << "{\"tri";  // a killed rank's half-written file
  d.Prepare(c, true);
  EXPECT_FALSE(fs::exists(dir / "trials" / ".trial_000002.json.tmp"));
  EXPECT_TRUE(fs::exists(d.TrialFile(1)));  // a finished trial is kept

  const fs::path orphan = Scratch("panoptes_campaign_orphan");
  fs::create_directories(orphan / "trials");
  std::ofstream(orphan / "trials" / "trial_000000.json") << "{}\n";
  EXPECT_NE(testing::InputErrorOf([&] { CampaignDirectory(orphan.string()).Prepare(c, false); }).find("has trials but no campaign.json"), std::string::npos);
  fs::remove_all(dir);
  fs::remove_all(orphan);
}

TEST(CampaignDirectory, AssemblyNamesAMissingOrCorruptTrial) {
  const fs::path dir = Scratch("panoptes_campaign_assemble");
  const CampaignDirectory d(dir.string());
  const auto c = ImuConfig(2);
  d.Prepare(c, false);
  d.WriteTrial(0, {{"trial", 0}, {"imu", {{"x", 1.0}}}});
  EXPECT_NE(testing::InputErrorOf([&] { d.Assemble(c); }).find("trial_000001.json: missing"), std::string::npos);
  std::ofstream(d.TrialFile(1)) << "{\"trial\": 1, \"imu\n";
  EXPECT_NE(testing::InputErrorOf([&] { d.Assemble(c); }).find("trial_000001.json: not JSON"), std::string::npos);
  d.WriteTrial(1, {{"trial", 1}, {"imu", {{"x", 3.0}}}});
  const auto r = d.Assemble(c);
  ASSERT_EQ(r.trials.size(), 2u);
  EXPECT_EQ(testing::FileBytes((dir / "trials.jsonl").string()), r.trials[0].dump() + "\n" + r.trials[1].dump() + "\n");
  EXPECT_EQ(nlohmann::json::parse(testing::FileBytes((dir / "summary.json").string())), SummariseTrials(c, r.trials));
  EXPECT_EQ(d.ReadTrials(), r.trials);
  EXPECT_EQ(d.ReadConfig().ToJson(), c.ToJson());
  fs::remove_all(dir);
}

TEST(RunCampaign, ResumedRunEndsAsTheFirstAndTheReportRebuildsFromTheFolder) {
  const fs::path dir = Scratch("panoptes_campaign_run");
  const auto c = ImuConfig(3);
  CampaignRunOptions o;
  o.plots = false;
  const auto out = RunCampaign(c, dir.string(), o);
  ASSERT_TRUE(out);
  EXPECT_TRUE(out->plots.empty());
  EXPECT_NE(out->plots_skipped.find("--no-plots"), std::string::npos);
  const std::string trials = testing::FileBytes((dir / "trials.jsonl").string()), report = testing::FileBytes((dir / "report.html").string());
  EXPECT_NE(report.find("Plots skipped"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / ".scratch"));

  // Trial 1 lost: --resume runs it alone and ends the same, byte for byte.
  fs::remove(CampaignDirectory(dir.string()).TrialFile(1));
  const auto t0 = fs::last_write_time(CampaignDirectory(dir.string()).TrialFile(0));
  o.resume = true;
  ASSERT_TRUE(RunCampaign(c, dir.string(), o));
  EXPECT_EQ(fs::last_write_time(CampaignDirectory(dir.string()).TrialFile(0)), t0);
  EXPECT_EQ(testing::FileBytes((dir / "trials.jsonl").string()), trials);

  fs::remove(dir / "report.html");
  RebuildCampaignReport(CampaignDirectory(dir.string()), false);
  EXPECT_EQ(testing::FileBytes((dir / "report.html").string()), report);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace panoptes::validation
