// Campaign config, trial streams and aggregates (validation/campaign.h) and the report's pieces
// (validation/report.h), without running a stage.
#include "validation/campaign.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "validation/report.h"

namespace panoptes::validation {
namespace {

std::string WriteFile(const std::string& name, const std::string& text) {
  const auto path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& yaml) {
  try {
    ReadCampaignConfig(WriteFile("campaign_test.yaml", yaml));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CampaignConfig, StrictYaml) {
  const auto c = ReadCampaignConfig(WriteFile("campaign_ok.yaml",
                                              "stages: [intrinsics, pano]\ntrials: 3\nseed: 7\nquick: true\ncameras: [cam2_lwir]\n"
                                              "parameters:\n  allan_hours: 0.5\nsweep:\n  parameter: extrinsic_rot_arcmin\n  values: [0.5, 2]\n"));
  EXPECT_EQ(c.TotalTrials(), 6);
  EXPECT_EQ(c.TrialParameters(4).at("extrinsic_rot_arcmin"), "2");
  EXPECT_EQ(c.TrialParameters(4).at("allan_hours"), "0.5");
  EXPECT_NE(ErrorOf("trails: 3\n").find("unknown key 'trails'"), std::string::npos);
  EXPECT_NE(ErrorOf("stages: [imu, optics]\n").find("unknown stage 'optics'"), std::string::npos);
  EXPECT_NE(ErrorOf("parameters:\n  views: 2\n").find("outside 4..100"), std::string::npos);
  EXPECT_NE(ErrorOf("parameters:\n  views: 9.5\n").find("not an integer"), std::string::npos);
  EXPECT_NE(ErrorOf("parameters:\n  imu_preset: gyrocompass\n").find("unknown preset"), std::string::npos);
  EXPECT_NE(ErrorOf("cameras: [cam9]\n").find("cam9"), std::string::npos);
  EXPECT_NE(ErrorOf("stages: [rig]\n").find("needs the intrinsics and imu"), std::string::npos);
  EXPECT_NE(ErrorOf("sweep:\n  parameter: views\n").find("missing 'values'"), std::string::npos);
  EXPECT_NE(ErrorOf("trials: many\n").find("wrong type"), std::string::npos);
  EXPECT_NE(ErrorOf("stages: [intrinsics, imu, rig, pano]\nparameters:\n  focal_rel: 0.001\n").find("rig stage estimates"),
            std::string::npos);
}

// Replicate r's streams are the same at every sweep value (common random numbers) and differ
// between replicates.
TEST(CampaignConfig, CommonRandomNumbers) {
  CampaignConfig c;
  c.trials = 4;
  c.sweep_parameter = "views";
  c.sweep_values = {"6", "9", "12"};
  EXPECT_EQ(c.TrialSeed(1), c.TrialSeed(5));
  EXPECT_EQ(c.TrialSeed(1), c.TrialSeed(9));
  EXPECT_NE(c.TrialSeed(1), c.TrialSeed(2));
  EXPECT_EQ(c.Replicate(10), 2);
  CampaignConfig other = c;
  other.seed = c.seed + 1;
  EXPECT_NE(other.TrialSeed(1), c.TrialSeed(1));
}

nlohmann::json FakeTrial(int t, double fx_err_over_std, const nlohmann::json& roll) {
  nlohmann::json j = {{"trial", t}, {"replicate", t}, {"seed", t}, {"parameters", nlohmann::json::object()}};
  j["intrinsics"]["cam"] = {{"fx", 100 + 2 * fx_err_over_std}, {"fy", 100}, {"cx", 50}, {"cy", 40},
                            {"dist", {0, 0, 0, 0, 0}},
                            {"std", {{"fx", 2}, {"fy", nullptr}, {"cx", 1}, {"cy", 1}, {"dist", {nullptr, nullptr, nullptr, nullptr, nullptr}}}},
                            {"truth", {{"fx", 100}, {"fy", 100}, {"cx", 50}, {"cy", 40}, {"dist", {0, 0, 0, 0, 0}}}}};
  j["imu"] = {{"roll_rms_err_deg", roll}};
  return j;
}

TEST(SummariseTrials, AggregatesAgainstHandComputed) {
  CampaignConfig c;
  c.trials = 5;
  std::vector<nlohmann::json> trials;
  const double z[5] = {1, -1, 2, 0, -2};
  const nlohmann::json roll[5] = {0.1, 0.2, nullptr, 0.4, 0.3};
  for (int t = 0; t < 5; ++t) trials.push_back(FakeTrial(t, z[t], roll[t]));
  trials[3]["failed"] = {{"stage", "imu"}, {"reason", "r"}};
  const auto s = SummariseTrials(c, trials);
  const auto& m = s["groups"][0]["metrics"]["imu.roll_rms_err_deg"];
  EXPECT_EQ(m["n"], 4);
  EXPECT_EQ(m["nulls"], 1);
  EXPECT_NEAR(m["mean"].get<double>(), 0.25, 1e-15);
  EXPECT_NEAR(m["std"].get<double>(), std::sqrt(0.05 / 3), 1e-15);  // n - 1
  // Type 7 on {0.1, 0.2, 0.3, 0.4}: p50 = 0.25, p95 at h = 2.85: 0.3 + 0.85 x 0.1.
  EXPECT_NEAR(m["p50"].get<double>(), 0.25, 1e-15);
  EXPECT_NEAR(m["p95"].get<double>(), 0.385, 1e-15);
  EXPECT_NEAR(m["p05"].get<double>(), 0.115, 1e-15);
  // (fx - truth) / std: RMS of {1, -1, 2, 0, -2} = sqrt(2); the 95 % band of a standard normal's
  // RMS over 5 samples is sqrt(chi2_5(0.025, 0.975) / 5) = [0.404, 1.601] (tables: 0.831, 12.833).
  const auto& k = s["groups"][0]["consistency"]["intrinsics.cam.fx"];
  EXPECT_NEAR(k["rms_err_over_std"].get<double>(), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(k["band95"][0].get<double>(), std::sqrt(0.831 / 5), 0.02);
  EXPECT_NEAR(k["band95"][1].get<double>(), std::sqrt(12.833 / 5), 0.02);
  EXPECT_TRUE(k["within_band"].get<bool>());
  EXPECT_FALSE(s["groups"][0]["consistency"].contains("intrinsics.cam.fy"));  // no std: not scored
  EXPECT_EQ(s["groups"][0]["failed"], 1);
  EXPECT_EQ(s["failures"]["imu: r"], 1);
}

TEST(Report, LookupAndBounds) {
  const nlohmann::json m = {{"rig", {{"cam1", {{"rot_err_deg", 0.01}}}, {"cam2", {{"rot_err_deg", 0.03}}}, {"refinement", {{"views", 3}}}}}};
  const auto found = report::Lookup(m, "rig.*.rot_err_deg");
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[1].first, "rig.cam2.rot_err_deg");
  EXPECT_EQ(report::Lookup(m, "rig.cam*.rot_err_deg").size(), 2u);  // a part is a glob
  EXPECT_TRUE(report::Lookup(m, "rig.*_vis.rot_err_deg").empty());
  const report::Bound b{"x", 0.02, std::nan(""), true, true, ""};
  EXPECT_TRUE(b.Holds(-0.01));
  EXPECT_FALSE(b.Holds(-0.02));
  EXPECT_FALSE(b.Holds(-0.02, true));  // no quick value: the same bound
  const report::Bound le{"x", 3, 4, false, false, ""};
  EXPECT_TRUE(le.Holds(3));
  EXPECT_FALSE(le.Holds(3.0001));
  EXPECT_TRUE(le.Holds(4, true));
  EXPECT_EQ(le.Text(true), "<= 4");
}

// The one table: a VIS camera's corner error under the VIS row, others under the general one;
// every row's pattern finds itself; the markdown has one row per bound.
TEST(Report, HeadlineBoundsTable) {
  ASSERT_NE(report::FindHeadlineBound("intrinsics.cam0_vis.corner_err_rms_px"), nullptr);
  EXPECT_EQ(report::FindHeadlineBound("intrinsics.cam0_vis.corner_err_rms_px")->bound, 0.05);
  EXPECT_EQ(report::FindHeadlineBound("intrinsics.cam2_lwir.corner_err_rms_px")->bound, 0.15);
  EXPECT_EQ(report::FindHeadlineBound("rig.cam1_swir.pairwise.err_over_std_max")->path, "rig.*.pairwise.err_over_std_max");
  EXPECT_EQ(report::FindHeadlineBound("rig.cam1_swir.no_such_metric"), nullptr);
  const auto md = report::HeadlineBoundsMarkdown();
  EXPECT_EQ(size_t(std::count(md.begin(), md.end(), '\n')), report::HeadlineBounds().size() + 2);
  EXPECT_EQ(report::HeadlineBoundsJson(true).size(), report::HeadlineBounds().size());
}

// Images are embedded as base64 (RFC 4648's "Man" -> "TWFu", padding for 1 and 2 bytes).
TEST(Report, EmbedsImagesAsBase64) {
  const auto dir = std::filesystem::temp_directory_path();
  report::Html html("t");
  html.Image(WriteFile("b64_3.bin", "Man"), "three");
  html.Image(WriteFile("b64_1.bin", "M"), "one");
  html.Image(WriteFile("b64_2.bin", "Ma"), "two");
  html.Markdown({"## A table", "", "| a | b |", "|---|---|", "| 1 | <2> |", "- item"});
  const std::string out = (dir / "report_test.html").string();
  html.Write(out);
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("base64,TWFu\""), std::string::npos);
  EXPECT_NE(text.find("base64,TQ==\""), std::string::npos);
  EXPECT_NE(text.find("base64,TWE=\""), std::string::npos);
  EXPECT_NE(text.find("<td>&lt;2&gt;</td>"), std::string::npos);
  EXPECT_NE(text.find("<li>item</li>"), std::string::npos);
  EXPECT_THROW(html.Image((dir / "no_such.png").string(), "x"), InputError);
}

}  // namespace
}  // namespace panoptes::validation
