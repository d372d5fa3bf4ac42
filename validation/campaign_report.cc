#include "validation/campaign_report.h"

#include <cmath>
#include <filesystem>
#include <set>

#include "validation/plots.h"
#include "validation/report.h"

namespace panoptes::validation {
namespace fs = std::filesystem;
namespace {

std::string FileName(const std::string& path) {
  std::string f;
  for (char c : path) f += std::isalnum(static_cast<unsigned char>(c)) || c == '_' ? c : '-';
  return f;
}

// The headline metrics (report::HeadlineBounds) that the trials hold, with their bound.
std::vector<std::pair<std::string, report::Bound>> HeadlinePaths(const std::vector<nlohmann::json>& trials) {
  std::vector<std::pair<std::string, report::Bound>> out;
  std::set<std::string> seen;
  for (const auto& b : report::HeadlineBounds())
    for (const auto& t : trials)
      for (const auto& [path, v] : report::Lookup(t, b.path))
        if (v.is_number() && seen.insert(path).second) out.push_back({path, b});
  return out;
}

}  // namespace

std::vector<std::string> PlotCampaign(const CampaignConfig& c, const nlohmann::json& summary, const std::vector<nlohmann::json>& trials,
                                      const std::string& dir) {
  std::vector<std::string> files;
  const int groups = int(summary["groups"].size());
  static const plots::Rgb kColours[] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189}, {140, 86, 75}};
  for (const auto& [path, bound] : HeadlinePaths(trials)) {
    std::vector<plots::Series> series;
    for (int g = 0; g < groups && g < 6; ++g) {
      plots::Series s;
      s.label = c.sweep_parameter.empty() ? path : c.sweep_parameter + " = " + c.sweep_values[size_t(g)];
      s.color = kColours[g];
      for (const auto& t : trials) {
        if (t["trial"].get<int>() / c.trials != g) continue;
        const auto found = report::Lookup(t, path);
        if (!found.empty() && found[0].second.is_number())
          s.x.push_back(bound.abs ? std::abs(found[0].second.get<double>()) : found[0].second.get<double>());
      }
      series.push_back(s);
    }
    const std::string png = (fs::path(dir) / ("hist_" + FileName(path) + ".png")).string();
    plots::Histogram(png, path + std::string(bound.abs ? " (absolute)" : "") + " over " + std::to_string(c.trials) + " trials", path, series,
                     std::max(5, std::min(30, c.trials / 2)));
    files.push_back(png);
  }
  // Metric against the swept parameter (numeric sweeps): the mean with its 95 % confidence band.
  std::vector<double> x;
  for (const auto& v : c.sweep_values) {
    try {
      size_t used = 0;
      x.push_back(std::stod(v, &used));
      if (used != v.size()) x.clear();
    } catch (const std::exception&) {
      x.clear();
    }
    if (x.empty()) break;
  }
  if (x.size() >= 2)
    for (const auto& [path, bound] : HeadlinePaths(trials)) {
      std::vector<double> y, lo, hi;
      for (const auto& g : summary["groups"]) {
        const auto& d = g["metrics"].value(path, nlohmann::json());
        const double m = d.is_object() && d["mean"].is_number() ? d["mean"].get<double>() : NAN;
        const double h = d.is_object() && d["std"].is_number() ? 1.96 * d["std"].get<double>() / std::sqrt(d["n"].get<double>()) : 0;
        y.push_back(m), lo.push_back(m - h), hi.push_back(m + h);
      }
      const std::string png = (fs::path(dir) / ("sweep_" + FileName(path) + ".png")).string();
      plots::LineWithBand(png, path + " against " + c.sweep_parameter + " (mean, 95 % band)", c.sweep_parameter, path, x, y, lo, hi);
      files.push_back(png);
    }
  return files;
}

void WriteCampaignReport(const CampaignConfig& c, const nlohmann::json& summary, const std::vector<nlohmann::json>& trials,
                         const std::vector<std::string>& plot_files, const std::string& plots_skipped, const std::string& path) {
  report::Html html("panoptes campaign report");
  html.Paragraph(std::to_string(trials.size()) + " trials of the stages " + nlohmann::json(c.stages).dump() +
                 ", master seed " + std::to_string(c.seed) + ". Every figure is measured against the simulator's ground truth.");
  html.Heading("Configuration");
  html.Preformatted(c.ToJson().dump(2));
  const auto headline = HeadlinePaths(trials);
  for (size_t gi = 0; gi < summary["groups"].size(); ++gi) {
    const auto& g = summary["groups"][gi];
    html.Heading(g.contains("value") ? c.sweep_parameter + " = " + g["value"].get<std::string>() : "All trials");
    html.Paragraph(std::to_string(g["trials"].get<int>()) + " trials, " + std::to_string(g["failed"].get<int>()) + " failed.");
    std::vector<std::vector<std::string>> rows;
    for (const auto& [p, bound] : headline) {
      const auto& d = g["metrics"].value(p, nlohmann::json());
      if (!d.is_object()) continue;
      int within = 0, n = 0;
      for (const auto& t : trials) {
        if (t["trial"].get<int>() / c.trials != int(gi)) continue;
        const auto f = report::Lookup(t, p);
        if (f.empty() || !f[0].second.is_number()) continue;
        ++n;
        within += bound.Holds(f[0].second.get<double>(), c.quick);
      }
      rows.push_back({p, std::to_string(d["n"].get<int>()), report::Format(d["mean"]), report::Format(d["std"]), report::Format(d["p05"]),
                      report::Format(d["p50"]), report::Format(d["p95"]), bound.Text(c.quick),
                      n ? std::to_string(within) + "/" + std::to_string(n) : "", within == n && n ? "holds" : "FAILS"});
    }
    html.Table({"metric", "n", "mean", "std", "p05", "p50", "p95", "bound", "trials within", "holds in every trial"}, rows);
    std::vector<std::vector<std::string>> cons;
    for (const auto& [name, e] : g["consistency"].items())
      cons.push_back({name, std::to_string(e["n"].get<int>()), report::Format(e["rms_err_over_std"], 3),
                      e["band95"].is_array() ? report::Format(e["band95"][0], 3) + " .. " + report::Format(e["band95"][1], 3) : "n/a",
                      e.contains("within_band") ? (e["within_band"].get<bool>() ? "holds" : "FAILS") : "n/a"});
    if (!cons.empty()) {
      html.Paragraph("Calibration of the uncertainty: each estimator's error over its own reported std, RMS over the trials, "
                     "against the 95 % band of a standard normal's RMS over that many trials.");
      html.Table({"estimator", "n", "RMS error / std", "95 % band", "within band"}, cons);
    }
  }
  html.Heading("Failures");
  std::vector<std::vector<std::string>> fails;
  for (const auto& [why, n] : summary["failures"].items()) fails.push_back({why, std::to_string(n.get<int>())});
  if (fails.empty()) html.Paragraph("No trial failed.");
  else html.Table({"stage: reason", "trials"}, fails);
  html.Heading("Plots");
  if (!plots_skipped.empty())
    html.Paragraph("Plots skipped: " + plots_skipped + ". `panoptes campaign report DIR` on a machine with a display (or under "
                   "`xvfb-run -a`) adds them from this folder's files.");
  for (const auto& f : plot_files) html.Image(f, fs::path(f).filename().string());
  html.Write(path);
}

}  // namespace panoptes::validation
