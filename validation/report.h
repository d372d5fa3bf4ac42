// Reports (issue 10): the headline metrics with the bounds the project holds them to, and one
// self-contained HTML file (plots embedded as data URIs) for the demo and for every campaign.
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace panoptes::validation::report {

// A headline metric's bound, the one table (HeadlineBounds) that the report, the tests
// (tests/common/headline.h, tests/e2e/demo_test.sh through `panoptes bounds --json`) and the
// README (`panoptes bounds`, checked by tests/e2e/readme_bounds_test.sh) take.
// `path` is dotted into metrics.json, each part a glob ("*" any camera, "*_vis" the VIS ones);
// bound: on the default scenario; quick: on `--quick` (9 views per camera, 6 per rig session)
// where fewer views loosen it, else NaN (the same); abs: the bound holds |value|; strict:
// value < bound, else value <= bound.
struct Bound {
  std::string path;
  double bound = 0, quick = std::nan("");
  bool abs = false, strict = true;
  std::string source;  // the issue or test that sets it
  double For(bool quick_run) const { return quick_run && !std::isnan(quick) ? quick : bound; }
  bool Holds(double value, bool quick_run = false) const;
  std::string Text(bool quick_run = false) const;  // "< 0.15", "|x| < 1e-3", "<= 3"
};
const std::vector<Bound>& HeadlineBounds();
// The first bound whose pattern matches a concrete path ("rig.cam1_swir.rot_err_deg"); nullptr
// when none does.
const Bound* FindHeadlineBound(const std::string& concrete_path);
// The table as JSON ([{path, bound, abs, strict, source}], the quick run's values with
// quick_run) and as the README's markdown table.
nlohmann::json HeadlineBoundsJson(bool quick_run);
std::string HeadlineBoundsMarkdown();

// Every (concrete path, value) of `metrics` that `pattern` matches.
std::vector<std::pair<std::string, nlohmann::json>> Lookup(const nlohmann::json& metrics, const std::string& pattern);

// "panoptes 0.1.0 (git <describe>)".
std::string SoftwareVersion();

class Html {
 public:
  explicit Html(std::string title);
  void Heading(const std::string& text, int level = 2);
  void Paragraph(const std::string& text);
  void Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  // The PNG embedded (base64); InputError naming the file when it cannot be read.
  void Image(const std::string& png, const std::string& caption);
  void Preformatted(const std::string& text);
  // The stages' report lines (markdown: headings, pipe tables, lists, paragraphs).
  void Markdown(const std::vector<std::string>& lines);
  // Written atomically (temp file, rename).
  void Write(const std::string& path) const;

 private:
  struct Section {
    int level;
    std::string text, id;
  };
  std::string title_, body_;
  std::vector<Section> contents_;  // the headings, for the table of contents
};

std::string Escape(const std::string& text);
std::string Format(double value, int precision = 4);
std::string Format(const nlohmann::json& value, int precision = 4);  // "null" for null

// The demo's bounds table: metric, value, bound, holds, source.
void BoundsTable(Html* html, const nlohmann::json& metrics);
// The error budget (RunErrorBudget's json): per source its parameters and metrics, the shares
// of each metric, and the inverse answer.
void ErrorBudgetSection(Html* html, const nlohmann::json& budget, const std::vector<std::string>& plots);

}  // namespace panoptes::validation::report
