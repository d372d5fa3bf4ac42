#include "validation/report.h"

#include "core/io/files.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <set>
#include <sstream>

#include <fnmatch.h>
#include <unistd.h>

#include "core/common/error.h"
#include "core/io/files.h"

#ifndef PANOPTES_GIT_DESCRIBE
#define PANOPTES_GIT_DESCRIBE "unknown"
#endif

namespace panoptes::validation::report {
namespace fs = std::filesystem;

bool Bound::Holds(double v, bool quick_run) const {
  const double x = abs ? std::abs(v) : v;
  return strict ? x < For(quick_run) : x <= For(quick_run);
}

std::string Bound::Text(bool quick_run) const {
  return std::string(abs ? "|x| " : "") + (strict ? "< " : "<= ") + Format(For(quick_run), 3);
}

const std::vector<Bound>& HeadlineBounds() {
  constexpr double kSame = std::numeric_limits<double>::quiet_NaN();
  static const std::vector<Bound> b = {
      {"intrinsics.*_vis.corner_err_rms_px", 0.05, kSame, false, true, "issue 2 (VIS)"},
      {"intrinsics.*.corner_err_rms_px", 0.15, kSame, false, true, "issue 2 (LWIR, and SWIR of the same 640x512 class)"},
      // 9 views instead of 15: the focal length's std roughly doubles.
      {"intrinsics.*.fx_rel_err", 1e-3, 3e-3, true, true, "issue 2"},
      {"intrinsics.*.fy_rel_err", 1e-3, 3e-3, true, true, "issue 2"},
      {"intrinsics.*.cx_err_px", 0.5, kSame, true, true, "issue 2"},
      {"intrinsics.*.cy_err_px", 0.5, kSame, true, true, "issue 2"},
      {"intrinsics.*.model_err_over_projection_std_max", 3, kSame, false, true, "the estimator's own projection std, 3 sigma"},
      {"intrinsics.*.model_err_aligned_over_std_max", 3, kSame, false, true, "the estimator's own projection std, 3 sigma"},
      {"imu.roll_rms_err_deg", 1, kSame, false, true, "issue 3"},
      {"imu.pitch_rms_err_deg", 1, kSame, false, true, "issue 3"},
      {"imu.level_err_max_deg", 0.05, kSame, false, true, "issue 3"},
      {"imu.gyro_scale_rel_err", 1e-3, kSame, false, true, "issue 3"},
      // 6 views per session instead of 10: the joint std grows by about 1.3.
      {"rig.*.rot_err_deg", 0.02, 0.06, false, true, "issue 8"},
      {"rig.*.trans_err_mm", 2, 3, false, true, "issue 8"},
      {"rig.*.err_over_std_max", 3, kSame, false, true, "the joint estimate's own std, 3 sigma"},
      {"rig.*.pairwise.err_over_std_max", 3, kSame, false, false, "issue 18 (the pairwise std with the intrinsics' covariance)"},
      {"rig.refinement.rms_px_after", 0.1, kSame, false, true, "issue 8"},
      {"cam_imu.optimal_rot_err_deg", 0.05, kSame, false, true, "issue 8"},
      {"lidar_cam.rot_err_deg", 0.1, kSame, false, true, "issue 8"},
      {"lidar_cam.trans_err_mm", 5, kSame, false, true, "issue 8"},
      {"lidar_cam.err_over_std_max", 3, kSame, false, true, "the calibration's own std, 3 sigma"},
      {"lrf_cam.rot_err_deg", 0.05, kSame, false, true, "issue 8"},
      {"lrf_cam.trans_err_mm", 5, kSame, false, true, "issue 8"},
      {"pano.with_range.err_arcmin_median", 1, kSame, false, false, "issue 9"},
      {"pano.with_range.err_arcmin_p95", 3, kSame, false, false, "issue 9"},
      {"pano.with_range.vis_vis_arcmin.p95", 3, kSame, false, false, "issue 9"},
      {"pano.with_range.vis_lwir_arcmin.p95", 3, kSame, false, false, "issue 9"},
  };
  return b;
}

namespace {
std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  return parts;
}

bool PartMatches(const std::string& pattern, const std::string& key) { return fnmatch(pattern.c_str(), key.c_str(), 0) == 0; }

void LookupInto(const nlohmann::json& j, const std::vector<std::string>& parts, size_t i, const std::string& path,
                std::vector<std::pair<std::string, nlohmann::json>>* out) {
  if (i == parts.size()) {
    out->push_back({path, j});
    return;
  }
  if (!j.is_object()) return;
  for (const auto& [k, v] : j.items())
    if (PartMatches(parts[i], k)) LookupInto(v, parts, i + 1, path.empty() ? k : path + "." + k, out);
}
}  // namespace

std::vector<std::pair<std::string, nlohmann::json>> Lookup(const nlohmann::json& metrics, const std::string& pattern) {
  std::vector<std::pair<std::string, nlohmann::json>> out;
  LookupInto(metrics, SplitPath(pattern), 0, "", &out);
  return out;
}

const Bound* FindHeadlineBound(const std::string& concrete_path) {
  const auto key = SplitPath(concrete_path);
  for (const auto& b : HeadlineBounds()) {
    const auto pat = SplitPath(b.path);
    bool match = pat.size() == key.size();
    for (size_t i = 0; match && i < pat.size(); ++i) match = PartMatches(pat[i], key[i]);
    if (match) return &b;
  }
  return nullptr;
}

nlohmann::json HeadlineBoundsJson(bool quick_run) {
  auto out = nlohmann::json::array();
  for (const auto& b : HeadlineBounds())
    out.push_back({{"path", b.path}, {"bound", b.For(quick_run)}, {"abs", b.abs}, {"strict", b.strict}, {"source", b.source}});
  return out;
}

std::string HeadlineBoundsMarkdown() {
  auto Cell = [](std::string t) {  // a pipe inside a table cell is escaped
    for (size_t i = t.find('|'); i != std::string::npos; i = t.find('|', i + 2)) t.insert(i, "\\");
    return t;
  };
  std::ostringstream md;
  md << "| metric (metrics.json) | default scenario | `--quick` | from |\n|---|---|---|---|\n";
  for (const auto& b : HeadlineBounds())
    md << "| `" << b.path << "` | " << Cell(b.Text(false)) << " | " << Cell(b.Text(true)) << " | " << b.source << " |\n";
  return md.str();
}

std::string SoftwareVersion() { return std::string("panoptes 0.1.0 (git ") + PANOPTES_GIT_DESCRIBE + ")"; }

std::string Escape(const std::string& t) {
  std::string o;
  for (char c : t) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string Format(double v, int precision) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream os;
  os << std::setprecision(precision) << v;
  return os.str();
}

std::string Format(const nlohmann::json& v, int precision) {
  if (v.is_number()) return Format(v.get<double>(), precision);
  if (v.is_null()) return "null";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  std::string out;  // an array or object as text: "a, b" or "k = v; k = v" (never raw JSON in a cell)
  for (const auto& [k, e] : v.items()) out += (out.empty() ? "" : v.is_array() ? ", " : "; ") + (v.is_object() ? k + " = " : "") + Format(e, precision);
  return v.is_array() ? "[" + out + "]" : out;
}

Html::Html(std::string title) : title_(std::move(title)) {}

void Html::Heading(const std::string& text, int level) {
  const std::string id = "s" + std::to_string(contents_.size() + 1);
  contents_.push_back({level, text, id});
  body_ += "<h" + std::to_string(level) + " id=\"" + id + "\">" + Escape(text) + "</h" + std::to_string(level) + ">\n";
}
void Html::Paragraph(const std::string& text) { body_ += "<p>" + Escape(text) + "</p>\n"; }
void Html::Preformatted(const std::string& text) { body_ += "<pre>" + Escape(text) + "</pre>\n"; }

void Html::Table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  body_ += "<div class=\"table\"><table>\n<tr>";
  for (const auto& h : header) body_ += "<th>" + Escape(h) + "</th>";
  body_ += "</tr>\n";
  for (const auto& r : rows) {
    body_ += "<tr>";
    for (const auto& c : r) {
      const std::string cls = c == "holds" ? " class=\"ok\"" : c == "FAILS" ? " class=\"fail\"" : "";
      body_ += "<td" + cls + ">" + Escape(c) + "</td>";
    }
    body_ += "</tr>\n";
  }
  body_ += "</table></div>\n";
}

void Html::Image(const std::string& png, const std::string& caption) {
  std::ifstream in(png, std::ios::binary);
  PANOPTES_INPUT_CHECK(in, png, "cannot read the plot for the report");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  static const char* kB64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string b64;
  b64.reserve(bytes.size() * 4 / 3 + 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = (uint32_t(uint8_t(bytes[i])) << 16) | (i + 1 < bytes.size() ? uint32_t(uint8_t(bytes[i + 1])) << 8 : 0) |
                       (i + 2 < bytes.size() ? uint32_t(uint8_t(bytes[i + 2])) : 0);
    b64 += kB64[(n >> 18) & 63];
    b64 += kB64[(n >> 12) & 63];
    b64 += i + 1 < bytes.size() ? kB64[(n >> 6) & 63] : '=';
    b64 += i + 2 < bytes.size() ? kB64[n & 63] : '=';
  }
  body_ += "<figure><img alt=\"" + Escape(caption) + "\" src=\"data:image/png;base64," + b64 + "\"><figcaption>" + Escape(caption) +
           "</figcaption></figure>\n";
}

void Html::Markdown(const std::vector<std::string>& lines) {
  std::vector<std::vector<std::string>> table;
  bool list = false;
  // A pipe table's row: cells split at each `|` no backslash escapes (`\|` is a pipe inside a
  // cell, code spans included, as in GitHub's markdown).
  auto cells = [](const std::string& l) {
    std::vector<std::string> c;
    std::string x;
    auto push = [&] {
      const size_t a = x.find_first_not_of(' '), b = x.find_last_not_of(' ');
      c.push_back(a == std::string::npos ? "" : x.substr(a, b - a + 1));
      x.clear();
    };
    for (size_t i = 1; i + 1 < l.size(); ++i) {
      if (l[i] == '\\' && l[i + 1] == '|') x += '|', ++i;
      else if (l[i] == '|') push();
      else x += l[i];
    }
    push();
    return c;
  };
  auto flush = [&] {
    if (!table.empty()) Table(table.front(), std::vector<std::vector<std::string>>(table.begin() + 1, table.end()));
    table.clear();
    if (list) body_ += "</ul>\n";
    list = false;
  };
  for (const auto& l : lines) {
    if (l.size() > 1 && l.front() == '|' && l.back() == '|') {
      if (l.find("---") == std::string::npos) table.push_back(cells(l));
      continue;
    }
    if (!table.empty()) flush();
    if (l.rfind("- ", 0) == 0) {
      if (!list) body_ += "<ul>\n";
      list = true;
      body_ += "<li>" + Escape(l.substr(2)) + "</li>\n";
      continue;
    }
    flush();
    if (l.rfind("### ", 0) == 0) Heading(l.substr(4), 4);
    else if (l.rfind("## ", 0) == 0) Heading(l.substr(3), 3);
    else if (l.rfind("# ", 0) == 0) Heading(l.substr(2), 2);
    else if (!l.empty()) Paragraph(l);
  }
  flush();
}

void Html::Write(const std::string& path) const {
  std::ostringstream out;
  out << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << Escape(title_) << "</title>\n"
      << "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
         "div.table{overflow-x:auto;max-width:100%;margin:1em 0}"
         "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}"
         "th{background:#eee}td.ok{background:#dfd}td.fail{background:#fbb}img{max-width:100%;border:1px solid #ccc}"
         "pre{background:#f6f6f6;padding:8px;overflow-x:auto}figure{margin:1em 0}figcaption{font-size:90%;color:#555}"
         "nav ul{columns:2;font-size:90%}</style></head><body>\n"
      << "<h1>" << Escape(title_) << "</h1>\n";
  // The table of contents: every section and subsection heading.
  out << "<nav><h2>Contents</h2><ul>\n";
  for (const auto& h : contents_)
    if (h.level <= 3) out << "<li" << (h.level == 3 ? " style=\"margin-left:1.5em\"" : "") << "><a href=\"#" << h.id << "\">" << Escape(h.text) << "</a></li>\n";
  out << "</ul></nav>\n";
  out << body_ << "<p><small>" << Escape(SoftwareVersion()) << "</small></p>\n"
      // For headless checks (tests/e2e/check_report.sh), on <body>: how many images decoded, how
      // far the page overflows its width (a table too wide for its box scrolls inside it), and
      // how many table cells hold raw JSON.
      << "<script>window.addEventListener('load',function(){var im=Array.from(document.images),b=document.body;"
         "b.setAttribute('data-images-shown',im.filter(function(i){return i.complete&&i.naturalWidth>0;}).length+'/'+im.length);"
         "b.setAttribute('data-page-overflow-px',Math.max(0,document.documentElement.scrollWidth-document.documentElement.clientWidth));"
         "b.setAttribute('data-json-cells',Array.from(document.querySelectorAll('td,th')).filter(function(c){return c.textContent.indexOf('{\"')>=0;}).length);});"
         "</script>\n</body></html>\n";
  io::WriteFileAtomically(path, out.str());
}

void BoundsTable(Html* html, const nlohmann::json& metrics) {
  std::vector<std::vector<std::string>> rows;
  const bool quick = metrics.value("quick", false);
  std::set<std::string> seen;  // a camera's metric under its first matching bound ("*_vis" before "*")
  for (const auto& b : HeadlineBounds())
    for (const auto& [path, v] : Lookup(metrics, b.path)) {
      if ((!v.is_number() && !v.is_null()) || !seen.insert(path).second) continue;
      rows.push_back({path, Format(v), b.Text(quick), v.is_number() ? (b.Holds(v.get<double>(), quick) ? "holds" : "FAILS") : "unresolved", b.source});
    }
  html->Table({"metric", "value", "bound", "holds", "bound from"}, rows);
}

void ErrorBudgetSection(Html* html, const nlohmann::json& budget, const std::vector<std::string>& plots) {
  html->Heading("Error budget of the ROI (pano stage, one error source at a time)");
  html->Paragraph("Each row: the pano stage with the true rig and each pixel's true depth, one error source switched on at the "
                  "magnitude the demo's calibration reached, " + std::to_string(budget["trials_per_run"].get<int>()) +
                  " replicates (common random numbers). Share: the source's excess over its baseline, in quadrature. "
                  "Corner noise enters through the intrinsics and extrinsics errors it causes.");
  std::vector<std::string> header = {"source", "over"};
  std::vector<std::string> keys;
  for (const auto& [k, label] : budget["metric_labels"].items()) keys.push_back(k), header.push_back(label.get<std::string>());
  for (const auto& k : keys) header.push_back("share of " + k);
  std::vector<std::vector<std::string>> rows;
  std::vector<std::vector<std::string>> inputs;  // each source's parameters, one row each
  auto row = [&](const std::string& name, const nlohmann::json& params, const std::string& over, const nlohmann::json& m) {
    for (const auto& [k, v] : params.items()) inputs.push_back({name, k, Format(v, 4)});
    std::vector<std::string> r = {name, over};
    for (const auto& k : keys) r.push_back(Format(m[k]["mean"], 3) + (m[k]["std"].is_number() ? " ± " + Format(m[k]["std"], 2) : ""));
    for (const auto& k : keys) {
      const auto& sh = budget["share"][k]["shares"];
      r.push_back(sh.contains(name) && sh[name].is_number() ? Format(100 * sh[name].get<double>(), 3) + " %" : "");
    }
    rows.push_back(r);
  };
  row("none", nlohmann::json::object(), "", budget["none"]);
  for (const auto& s : budget["sources"]) row(s["name"], s["parameters"], s["over"], s["metrics"]);
  row("all", budget["all"]["parameters"], "", budget["all"]["metrics"]);
  html->Table(header, rows);
  html->Paragraph("The sources' inputs (each error source's magnitudes; `all`: every source at once).");
  html->Table({"source", "parameter", "value"}, inputs);
  std::vector<std::vector<std::string>> check;
  for (const auto& k : keys)
    check.push_back({k, Format(budget["share"][k]["root_sum_square"], 3), Format(budget["share"][k]["all_on"], 3)});
  html->Paragraph("Check of the quadrature model: the root sum of squares of the sources against all sources on together.");
  html->Table({"metric", "root sum of squares", "all on"}, check);
  const auto& inv = budget["inverse"];
  html->Heading("Inverse question", 3);
  std::string answer = inv["largest_within_bound"].is_number()
                           ? Format(inv["largest_within_bound"], 3)
                           : "not resolved (" + inv.value("why_null", std::string("?")) + ")";
  html->Paragraph("The largest " + inv["parameter"].get<std::string>() + " (1 sigma per axis; " + inv["others"].get<std::string>() +
                  ") that keeps the ROI's p95 registration error within " + Format(inv["bound_arcmin"], 3) + " arcmin: " + answer + ".");
  std::vector<std::vector<std::string>> curve;
  for (const auto& c : inv["curve"]) curve.push_back({Format(c["value"], 3), Format(c["p95_mean"], 3), Format(c["p95_std"], 3)});
  html->Table({inv["parameter"].get<std::string>(), "p95 mean (arcmin)", "p95 std"}, curve);
  for (const auto& p : plots) html->Image(p, fs::path(p).filename().string());
}

}  // namespace panoptes::validation::report
