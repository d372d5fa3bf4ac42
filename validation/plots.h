// PNG plots through VTK's 2-D charts (vtkChartXY). Debian's VTK renders through X, so a display
// is needed: run under `xvfb-run -a`. Without one, every function throws InputError("plots", ...)
// instead of the segfault inside XSync that VTK gives.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace panoptes::validation::plots {

using Rgb = std::array<unsigned char, 3>;

struct Series {
  std::string label;
  std::vector<double> x, y;
  Rgb color{31, 119, 180};
};

// Why plots cannot be made here ("no X display (DISPLAY is unset) ..."), or empty when an X
// display is reachable (its connection is then held for the process's life).
std::string NoDisplayReason();
// Throws InputError("plots", NoDisplayReason()) when no X display is reachable.
void RequireDisplay();

// Scatter of points; image_rows > 0 draws image coordinates (row 0 at the top, y axis labelled
// in rows), with the frame [0, image_cols) x [0, image_rows) as the plot range.
void Scatter(const std::string& png, const std::string& title, const std::string& xlabel,
             const std::string& ylabel, const std::vector<Series>& series, int image_cols = 0,
             int image_rows = 0);

// Arrows from `base` along `vec` * scale, over an image frame (row 0 at the top).
struct Arrows {
  std::vector<double> base_u, base_v, vec_u, vec_v;
};
void VectorField(const std::string& png, const std::string& title, const Arrows& arrows, double scale,
                 int image_cols, int image_rows);

// Histogram of each series' x values in `bins` equal bins over [0, max of all].
void Histogram(const std::string& png, const std::string& title, const std::string& xlabel,
               const std::vector<Series>& series, int bins);

// Lines on log-log axes (x, y > 0), e.g. Allan deviation.
void LogLog(const std::string& png, const std::string& title, const std::string& xlabel,
            const std::string& ylabel, const std::vector<Series>& series);

// A line of `y` against `x` with its confidence band [lo, hi] drawn as two thin lines.
void LineWithBand(const std::string& png, const std::string& title, const std::string& xlabel, const std::string& ylabel,
                  const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& lo,
                  const std::vector<double>& hi);

// Bars of `values`, one per label.
void Bars(const std::string& png, const std::string& title, const std::string& ylabel, const std::vector<std::string>& labels,
          const std::vector<double>& values);

// A scalar field on a cols x rows grid spanning an image frame (row-major, row 0 at the top;
// NaN drawn grey), as a colour map with a legend titled `label`.
struct Grid {
  int cols = 0, rows = 0;
  std::vector<double> values;
  std::string label;
};
void HeatMap(const std::string& png, const std::string& title, const Grid& grid, int image_cols, int image_rows);

}  // namespace panoptes::validation::plots
