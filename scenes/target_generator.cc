#include "scenes/target_generator.h"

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

Scene MakeChessboardTarget(const TargetOptions& o) {
  Scene scene;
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
  scene.materials = {plate, squares};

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
      const uint32_t base = uint32_t(m.positions.size());
      for (auto [x, y] : {std::pair{xs[i], ys[j]}, {xs[i + 1], ys[j]}, {xs[i + 1], ys[j + 1]}, {xs[i], ys[j + 1]}})
        m.positions.push_back(TargetSurfacePoint(o, x, y).cast<float>());
      m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
  scene.meshes = {mplate, msquares};
  scene.node_count = 2;
  return scene;
}

}  // namespace panoptes::scenes
