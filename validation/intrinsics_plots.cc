// Plots of the intrinsics stage: the paper's Fig. 3 / 4 distortion vector fields (estimate and
// its error against truth), corner coverage, per-band corner-error histograms, and the Fig. 2
// vs Fig. 3 coverage plans.
#include <sstream>

#include "validation/intrinsics_stage.h"
#include "validation/plots.h"

namespace panoptes::validation {
namespace {

const plots::Rgb kColors[] = {{31, 119, 180}, {255, 127, 14}, {214, 39, 40}, {44, 160, 44}};

plots::Arrows ToArrows(const std::vector<FieldSample>& field) {
  plots::Arrows a;
  for (const auto& f : field) {
    a.base_u.push_back(f.at.x());
    a.base_v.push_back(f.at.y());
    a.vec_u.push_back(f.vec.x());
    a.vec_v.push_back(f.vec.y());
  }
  return a;
}

double MaxNorm(const std::vector<FieldSample>& field) {
  double m = 0;
  for (const auto& f : field) m = std::max(m, f.vec.norm());
  return m;
}

plots::Series CornerSeries(const CameraRun& r, const std::string& label, plots::Rgb color) {
  plots::Series s{label, {}, {}, color};
  for (const auto& view : r.views)
    for (const auto& p : view.image_points) {
      s.x.push_back(p.x());
      s.y.push_back(p.y());
    }
  return s;
}

std::string Sci(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

}  // namespace

std::vector<std::string> PlotIntrinsicsStage(const IntrinsicsStageResult& result, const std::string& dir) {
  std::vector<std::string> files;
  std::vector<plots::Series> hist;
  for (size_t i = 0; i < result.cameras.size(); ++i) {
    const auto& r = result.cameras[i];
    const int W = r.truth.width, H = r.truth.height;
    const auto dist = DistortionField(r.summary.camera, 17, 13);
    const double dscale = 0.06 * W / std::max(1e-9, MaxNorm(dist));
    files.push_back(dir + "/" + r.name + "_distortion_field.png");
    plots::VectorField(files.back(), r.name + ": estimated lens distortion (arrows x" + Sci(dscale) + ")",
                       ToArrows(dist), dscale, W, H);
    const auto err = ModelErrorField(r.truth, r.summary.camera, 17, 13);
    const double emax = MaxNorm(err);
    const double escale = 0.06 * W / std::max(1e-9, emax);
    files.push_back(dir + "/" + r.name + "_error_field.png");
    plots::VectorField(files.back(),
                       r.name + ": model error vs truth, max " + Sci(emax) + " px (arrows x" + Sci(escale) + ")",
                       ToArrows(err), escale, W, H);
    if (r.summary.covariance_ok) {
      const auto& pu = r.summary.projection;
      files.push_back(dir + "/" + r.name + "_projection_std.png");
      plots::HeatMap(files.back(),
                     r.name + ": projection std over the frame (intrinsics covariance), max " + Sci(pu.max_px) +
                         " px, RMS " + Sci(pu.rms_px) + " px",
                     {pu.cols, pu.rows, pu.std_px, "std (px)"}, W, H);
    }
    files.push_back(dir + "/" + r.name + "_coverage.png");
    plots::Scatter(files.back(),
                   r.name + ": detected corners, coverage " + Sci(100 * r.summary.coverage) + " % of the frame",
                   "u (px)", "v (px)", {CornerSeries(r, r.name, kColors[i % 4])}, W, H);
    hist.push_back({r.name + " (" + r.band + ")", r.errors.corner_err_px, {}, kColors[i % 4]});
  }
  files.push_back(dir + "/corner_error_histogram.png");
  plots::Histogram(files.back(), "Detected corner error against projected truth, per band", "error (px)", hist, 40);
  if (!result.one_sided.empty()) {
    const auto& a = result.cameras[0];
    const auto& b = result.one_sided[0];
    files.push_back(dir + "/coverage_plans.png");
    plots::Scatter(files.back(),
                   a.name + ": Fig. 2 plan (coverage " + Sci(100 * a.summary.coverage) + " %) vs Fig. 3 plan (" +
                       Sci(100 * b.summary.coverage) + " %)",
                   "u (px)", "v (px)",
                   {CornerSeries(a, "whole frame (Fig. 2)", kColors[0]), CornerSeries(b, "one side (Fig. 3)", kColors[1])},
                   a.truth.width, a.truth.height);
    const auto err = ModelErrorField(b.truth, b.summary.camera, 17, 13);
    const double emax = MaxNorm(err);
    const double escale = 0.06 * b.truth.width / std::max(1e-9, emax);
    files.push_back(dir + "/" + b.name + "_one_sided_error_field.png");
    plots::VectorField(files.back(),
                       b.name + " one-sided plan: model error vs truth, max " + Sci(emax) + " px (arrows x" +
                           Sci(escale) + ")",
                       ToArrows(err), escale, b.truth.width, b.truth.height);
  }
  return files;
}

}  // namespace panoptes::validation
