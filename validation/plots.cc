#include "validation/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <X11/Xlib.h>
#include <vtkAxis.h>
#include <vtkChartHistogram2D.h>
#include <vtkChartLegend.h>
#include <vtkColorLegend.h>
#include <vtkColorTransferFunction.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPlotBar.h>
#include <vtkPlotLine.h>
#include <vtkPlotPoints.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkStringArray.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>
#include <vtkWindowToImageFilter.h>

#include "core/common/error.h"

namespace panoptes::validation::plots {
namespace {

vtkSmartPointer<vtkTable> MakeTable(const std::vector<double>& x, const std::vector<double>& y,
                                    const std::string& yname) {
  auto t = vtkSmartPointer<vtkTable>::New();
  vtkNew<vtkDoubleArray> ax, ay;
  ax->SetName("x");
  ay->SetName(yname.empty() ? "y" : yname.c_str());
  t->AddColumn(ax);
  t->AddColumn(ay);
  t->SetNumberOfRows(vtkIdType(x.size()));
  for (size_t i = 0; i < x.size(); ++i) {
    t->SetValue(vtkIdType(i), 0, x[i]);
    t->SetValue(vtkIdType(i), 1, y[i]);
  }
  return t;
}

void SaveView(vtkContextView* view, const std::string& png) {
  std::filesystem::create_directories(std::filesystem::path(png).parent_path());
  view->GetRenderWindow()->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(view->GetRenderWindow());
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(png.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  PANOPTES_INPUT_CHECK(std::filesystem::exists(png), png, "plot could not be written");
}

// A view that renders off screen into its PNG: white, w x h, and without the interactor that
// vtkContextView makes (Render() would initialise it: another X connection, which VTK passes on
// unchecked to XSync when it is refused). A PNG needs no interaction.
void PrepareOffscreenView(vtkContextView* view, int w, int h) {
  RequireDisplay();
  view->SetInteractor(nullptr);
  view->GetRenderer()->SetBackground(1.0, 1.0, 1.0);
  view->GetRenderWindow()->SetSize(w, h);
  view->GetRenderWindow()->SetOffScreenRendering(1);
}

struct Canvas {
  vtkNew<vtkContextView> view;
  vtkNew<vtkChartXY> chart;
  explicit Canvas(const std::string& title, int w = 900, int h = 700) {
    PrepareOffscreenView(view, w, h);
    view->GetScene()->AddItem(chart);
    chart->SetTitle(title);
    chart->GetTitleProperties()->SetFontSize(16);
  }
  void Labels(const std::string& x, const std::string& y) {
    chart->GetAxis(vtkAxis::BOTTOM)->SetTitle(x);
    chart->GetAxis(vtkAxis::LEFT)->SetTitle(y);
  }
  // Image frame: x in [0, cols], y drawn as -row so row 0 is at the top, ticks labelled in rows.
  void ImageFrame(int cols, int rows) {
    auto* bx = chart->GetAxis(vtkAxis::BOTTOM);
    bx->SetBehavior(vtkAxis::FIXED);
    bx->SetRange(0, cols);
    auto* ly = chart->GetAxis(vtkAxis::LEFT);
    ly->SetBehavior(vtkAxis::FIXED);
    ly->SetRange(-rows, 0);
    vtkNew<vtkDoubleArray> pos;
    vtkNew<vtkStringArray> lab;
    const int step = rows > 600 ? 200 : 100;
    for (int r = 0; r <= rows; r += step) {
      pos->InsertNextValue(-r);
      lab->InsertNextValue(std::to_string(r));
    }
    ly->SetCustomTickPositions(pos, lab);
  }
  void Save(const std::string& png) { SaveView(view, png); }
};

}  // namespace

std::string NoDisplayReason() {
  const char* d = std::getenv("DISPLAY");
  if (!d || !*d) return "no X display (DISPLAY is unset): VTK renders through X; run under `xvfb-run -a`";
  // One connection held for the process's life: an X server resets when its last client
  // disconnects (Xvfb under xvfb-run does), and a plot whose window connects during that reset
  // is refused ("bad X server connection", or a null display in XSync). Each plot's window
  // connects and disconnects; this one keeps the server from ever emptying.
  static Display* const held = XOpenDisplay(d);
  if (!held) return std::string("cannot open X display '") + d + "'; run under `xvfb-run -a`";
  return "";
}

void RequireDisplay() {
  if (const std::string why = NoDisplayReason(); !why.empty()) throw InputError("plots", why);
}

void Scatter(const std::string& png, const std::string& title, const std::string& xlabel, const std::string& ylabel,
             const std::vector<Series>& series, int image_cols, int image_rows) {
  Canvas c(title);
  c.Labels(xlabel, ylabel);
  for (const auto& s : series) {
    std::vector<double> y = s.y;
    if (image_rows > 0) for (auto& v : y) v = -v;
    auto t = MakeTable(s.x, y, s.label);
    vtkPlot* p = c.chart->AddPlot(vtkChart::POINTS);
    p->SetInputData(t, 0, 1);
    p->SetColor(s.color[0], s.color[1], s.color[2], 255);
    p->SetLabel(s.label);
    static_cast<vtkPlotPoints*>(p)->SetMarkerSize(4);
  }
  if (image_rows > 0) c.ImageFrame(image_cols, image_rows);
  c.chart->SetShowLegend(series.size() > 1);
  c.Save(png);
}

void VectorField(const std::string& png, const std::string& title, const Arrows& a, double scale, int cols, int rows) {
  Canvas c(title, 1000, int(1000.0 * rows / cols) + 80);
  c.Labels("u (px)", "v (px)");
  std::vector<double> x, y, bx, by;
  for (size_t i = 0; i < a.base_u.size(); ++i) {
    const double u0 = a.base_u[i], v0 = -a.base_v[i];
    const double du = a.vec_u[i] * scale, dv = -a.vec_v[i] * scale;
    const double u1 = u0 + du, v1 = v0 + dv;
    x.insert(x.end(), {u0, u1});
    y.insert(y.end(), {v0, v1});
    // Arrow head: two short strokes back from the tip at +-25 degrees.
    const double len = std::hypot(du, dv);
    if (len > 1e-9) {
      const double h = 0.25 * len, ca = std::cos(0.44), sa = std::sin(0.44);
      const double ux = -du / len, uy = -dv / len;
      x.insert(x.end(), {u1, u1 + h * (ca * ux - sa * uy), u1, u1 + h * (ca * ux + sa * uy)});
      y.insert(y.end(), {v1, v1 + h * (sa * ux + ca * uy), v1, v1 + h * (-sa * ux + ca * uy)});
    }
    bx.push_back(u0);
    by.push_back(v0);
  }
  auto t = MakeTable(x, y, "arrows");
  auto* line = vtkPlotLine::SafeDownCast(c.chart->AddPlot(vtkChart::LINE));
  line->SetInputData(t, 0, 1);
  line->SetPolyLine(false);  // consecutive pairs are separate segments
  line->SetColor(31, 119, 180, 255);
  line->SetWidth(1.5);
  auto tb = MakeTable(bx, by, "base");
  vtkPlot* pts = c.chart->AddPlot(vtkChart::POINTS);
  pts->SetInputData(tb, 0, 1);
  pts->SetColor(0, 0, 0, 255);
  static_cast<vtkPlotPoints*>(pts)->SetMarkerSize(2);
  c.ImageFrame(cols, rows);
  c.Save(png);
}

void Histogram(const std::string& png, const std::string& title, const std::string& xlabel,
               const std::vector<Series>& series, int bins) {
  Canvas c(title);
  c.Labels(xlabel, "fraction of samples");
  double hi = 0;
  for (const auto& s : series) for (double v : s.x) hi = std::max(hi, v);
  hi = hi > 0 ? hi * 1.0001 : 1.0;
  const double w = hi / bins;
  for (const auto& s : series) {
    std::vector<double> centre(bins), frac(bins, 0.0);
    for (int b = 0; b < bins; ++b) centre[b] = (b + 0.5) * w;
    for (double v : s.x) frac[std::min(bins - 1, int(v / w))] += 1.0 / std::max<size_t>(1, s.x.size());
    auto t = MakeTable(centre, frac, s.label);
    vtkPlot* p = c.chart->AddPlot(vtkChart::LINE);
    p->SetInputData(t, 0, 1);
    p->SetColor(s.color[0], s.color[1], s.color[2], 255);
    p->SetWidth(2.5);
    p->SetLabel(s.label);
  }
  c.chart->SetShowLegend(true);
  c.Save(png);
}

void LogLog(const std::string& png, const std::string& title, const std::string& xlabel, const std::string& ylabel,
            const std::vector<Series>& series) {
  Canvas c(title);
  c.Labels(xlabel, ylabel);
  c.chart->GetAxis(vtkAxis::BOTTOM)->SetLogScale(true);
  c.chart->GetAxis(vtkAxis::LEFT)->SetLogScale(true);
  for (const auto& s : series) {
    auto t = MakeTable(s.x, s.y, s.label);
    vtkPlot* p = c.chart->AddPlot(vtkChart::LINE);
    p->SetInputData(t, 0, 1);
    p->SetColor(s.color[0], s.color[1], s.color[2], 255);
    p->SetWidth(2.0);
    p->SetLabel(s.label);
  }
  c.chart->SetShowLegend(true);
  c.Save(png);
}

void LineWithBand(const std::string& png, const std::string& title, const std::string& xlabel, const std::string& ylabel,
                  const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& lo,
                  const std::vector<double>& hi) {
  Canvas c(title);
  c.Labels(xlabel, ylabel);
  const std::vector<std::pair<const std::vector<double>*, std::string>> lines = {{&y, "mean"}, {&lo, "95 % band"}, {&hi, "95 % band "}};
  for (size_t i = 0; i < lines.size(); ++i) {
    auto t = MakeTable(x, *lines[i].first, lines[i].second);
    vtkPlot* p = c.chart->AddPlot(vtkChart::LINE);
    p->SetInputData(t, 0, 1);
    p->SetColor(31, 119, 180, i == 0 ? 255 : 140);
    p->SetWidth(i == 0 ? 2.5f : 1.0f);
    p->SetLabel(lines[i].second);
    if (i > 0) p->GetPen()->SetLineType(vtkPen::DASH_LINE);
  }
  c.chart->SetShowLegend(true);
  c.Save(png);
}

void Bars(const std::string& png, const std::string& title, const std::string& ylabel, const std::vector<std::string>& labels,
          const std::vector<double>& values) {
  PANOPTES_CHECK_EQ(labels.size(), values.size());
  Canvas c(title);
  c.Labels("", ylabel);
  std::vector<double> x(values.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = double(i + 1);
  auto t = MakeTable(x, values, ylabel);
  vtkPlot* p = c.chart->AddPlot(vtkChart::BAR);
  p->SetInputData(t, 0, 1);
  p->SetColor(31, 119, 180, 255);
  vtkNew<vtkDoubleArray> pos;
  vtkNew<vtkStringArray> lab;
  for (size_t i = 0; i < labels.size(); ++i) {
    pos->InsertNextValue(x[i]);
    lab->InsertNextValue(labels[i]);
  }
  auto* bx = c.chart->GetAxis(vtkAxis::BOTTOM);
  bx->SetCustomTickPositions(pos, lab);
  bx->SetBehavior(vtkAxis::FIXED);
  bx->SetRange(0.3, double(labels.size()) + 0.7);
  c.Save(png);
}

void HeatMap(const std::string& png, const std::string& title, const Grid& g, int image_cols, int image_rows) {
  PANOPTES_CHECK(g.cols >= 2 && g.rows >= 2 && g.values.size() == size_t(g.cols) * g.rows);
  vtkNew<vtkContextView> view;
  PrepareOffscreenView(view, 1000, int(1000.0 * image_rows / image_cols) + 80);
  vtkNew<vtkChartHistogram2D> chart;
  view->GetScene()->AddItem(chart);
  chart->SetTitle(title);
  chart->GetTitleProperties()->SetFontSize(16);
  // Image rows grow downwards: the grid is drawn at y = -v, row 0 on top.
  vtkNew<vtkImageData> data;
  data->SetExtent(0, g.cols - 1, 0, g.rows - 1, 0, 0);
  data->SetOrigin(0, -(image_rows - 1.0), 0);
  data->SetSpacing((image_cols - 1.0) / (g.cols - 1), (image_rows - 1.0) / (g.rows - 1), 1);
  data->AllocateScalars(VTK_DOUBLE, 1);
  double hi = 0;
  for (double v : g.values)
    if (std::isfinite(v)) hi = std::max(hi, v);
  hi = hi > 0 ? hi : 1.0;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      *static_cast<double*>(data->GetScalarPointer(c, g.rows - 1 - r, 0)) = g.values[size_t(r) * g.cols + c];
  chart->SetInputData(data);
  vtkNew<vtkColorTransferFunction> tf;
  tf->AddRGBPoint(0.0, 0.05, 0.05, 0.45);
  tf->AddRGBPoint(0.35 * hi, 0.1, 0.55, 0.75);
  tf->AddRGBPoint(0.7 * hi, 0.95, 0.8, 0.2);
  tf->AddRGBPoint(hi, 0.75, 0.05, 0.05);
  tf->SetNanColor(0.6, 0.6, 0.6);
  chart->SetTransferFunction(tf);
  chart->GetAxis(vtkAxis::BOTTOM)->SetTitle("u (px)");
  chart->GetAxis(vtkAxis::LEFT)->SetTitle("-v (px)");
  chart->SetShowLegend(true);
  if (auto* legend = vtkColorLegend::SafeDownCast(chart->GetLegend())) legend->SetTitle(g.label.c_str());
  SaveView(view, png);
}

}  // namespace panoptes::validation::plots
