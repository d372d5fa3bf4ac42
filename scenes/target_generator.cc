#include "scenes/target_generator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace panoptes::scenes {

bool TargetOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  auto unit = [](double v) { return v >= 0 && v <= 1; };
  if (cols < 2 || rows < 2) os << "board " << cols << "x" << rows << " must have >= 2x2 inner corners";
  else if (!(square_m > 0)) os << "square_m = " << square_m << " must be > 0";
  else if (!(border_m >= 0)) os << "border_m = " << border_m << " must be >= 0";
  else if (!(plate_temperature_K > 0)) os << "plate_temperature_K = " << plate_temperature_K << " must be > 0 K";
  else if (!unit(plate_emissivity) || !unit(square_emissivity)) os << "emissivities must be in [0, 1]";
  else if (!unit(plate_vis_albedo) || !unit(square_vis_albedo) || !unit(plate_swir_reflectance) ||
           !unit(square_swir_reflectance)) os << "albedos and reflectances must be in [0, 1]";
  else if (subdivisions < 1 || subdivisions > 64) os << "subdivisions = " << subdivisions << " must be in 1..64";
  else if (!std::isfinite(warp_m)) os << "warp_m must be finite";
  else return true;
  if (why) *why = os.str();
  return false;
}

Eigen::Vector3d TargetSurfacePoint(const TargetOptions& o, double x, double y) {
  const double x0 = -o.square_m - o.border_m, x1 = o.cols * o.square_m + o.border_m;
  const double y0 = -o.square_m - o.border_m, y1 = o.rows * o.square_m + o.border_m;
  const double u = (2 * x - x0 - x1) / (x1 - x0), v = (2 * y - y0 - y1) / (y1 - y0);
  const double z = -o.warp_m * (1.0 - 0.5 * (u * u + v * v)) + 0.0;  // + 0.0: no -0 in files
  return {x, y, z};
}

namespace {

// The heated plate's paint and the polished metal of its squares.
std::vector<Material> TargetMaterials(const TargetOptions& o) {
  Material plate, squares;
  plate.name = "heated_plate";
  plate.vis_albedo.setConstant(float(o.plate_vis_albedo));
  plate.swir_reflectance = float(o.plate_swir_reflectance);
  plate.lwir_emissivity = float(o.plate_emissivity);
  plate.temperature_K = float(o.plate_temperature_K);
  squares.name = "low_emissivity_squares";
  squares.vis_albedo.setConstant(float(o.square_vis_albedo));
  squares.swir_reflectance = float(o.square_swir_reflectance);
  squares.lwir_emissivity = float(o.square_emissivity);
  squares.temperature_K = float(std::isnan(o.square_temperature_K) ? o.plate_temperature_K : o.square_temperature_K);
  return {plate, squares};
}

void AddQuad(Mesh& m, const std::array<Eigen::Vector3d, 4>& corners) {
  const uint32_t base = uint32_t(m.positions.size());
  for (const auto& c : corners) m.positions.push_back(c.cast<float>());
  m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

}  // namespace

Scene MakeChessboardTarget(const TargetOptions& o) {
  Scene scene;
  scene.materials = TargetMaterials(o);

  // Grid breakpoints: the plate edges and every 1/subdivisions of a square over the board.
  const double s = o.square_m;
  auto breakpoints = [&](int n) {
    std::vector<double> b{-s - o.border_m};
    for (int k = 0; k <= (n + 1) * o.subdivisions; ++k) b.push_back(-s + k * s / o.subdivisions);
    b.push_back(n * s + o.border_m);
    if (o.border_m == 0) { b.erase(b.begin()); b.pop_back(); }
    return b;
  };
  const auto xs = breakpoints(o.cols), ys = breakpoints(o.rows);
  Mesh mplate, msquares;
  mplate.name = "plate";
  mplate.material = 0;
  msquares.name = "squares";
  msquares.material = 1;
  for (size_t j = 0; j + 1 < ys.size(); ++j)
    for (size_t i = 0; i + 1 < xs.size(); ++i) {
      const double cx = 0.5 * (xs[i] + xs[i + 1]), cy = 0.5 * (ys[j] + ys[j + 1]);
      // Square (a, b) spans [(a-1)s, a s] x [(b-1)s, b s], a in 0..cols, b in 0..rows.
      const int a = int(std::floor(cx / s)) + 1, b = int(std::floor(cy / s)) + 1;
      const bool on_board = a >= 0 && a <= o.cols && b >= 0 && b <= o.rows;
      Mesh& m = (on_board && (a + b) % 2 == 0) ? msquares : mplate;
      AddQuad(m, {TargetSurfacePoint(o, xs[i], ys[j]), TargetSurfacePoint(o, xs[i + 1], ys[j]), TargetSurfacePoint(o, xs[i + 1], ys[j + 1]),
                  TargetSurfacePoint(o, xs[i], ys[j + 1])});
    }
  scene.meshes = {mplate, msquares};
  scene.node_count = 2;
  return scene;
}

Scene MakeAprilGridTarget(const calib::AprilGridSpec& grid, const TargetOptions& o) {
  Scene scene;
  scene.materials = TargetMaterials(o);
  const auto dark = calib::AprilGridDarkRegions(grid);
  const Eigen::AlignedBox2d extent = calib::AprilGridExtent(grid);
  // Every edge of the pattern splits the plate; each cell is paint or metal by its centre.
  std::vector<double> xs{extent.min().x(), extent.max().x()}, ys{extent.min().y(), extent.max().y()};
  for (const auto& b : dark) xs.push_back(b.min().x()), xs.push_back(b.max().x()), ys.push_back(b.min().y()), ys.push_back(b.max().y());
  for (auto* v : {&xs, &ys}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }), v->end());
  }
  Mesh paint, metal;
  paint.name = "plate", paint.material = 0;
  metal.name = "squares", metal.material = 1;
  for (size_t j = 0; j + 1 < ys.size(); ++j)
    for (size_t i = 0; i + 1 < xs.size(); ++i) {
      const Eigen::Vector2d centre(0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1]));
      const bool is_dark = std::any_of(dark.begin(), dark.end(), [&](const Eigen::AlignedBox2d& b) { return b.contains(centre); });
      AddQuad(is_dark ? paint : metal, {Eigen::Vector3d(xs[i], ys[j], 0), Eigen::Vector3d(xs[i + 1], ys[j], 0), Eigen::Vector3d(xs[i + 1], ys[j + 1], 0),
                                        Eigen::Vector3d(xs[i], ys[j + 1], 0)});
    }
  scene.meshes = {paint, metal};
  scene.node_count = 2;
  return scene;
}

}  // namespace panoptes::scenes
