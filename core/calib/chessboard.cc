#include "core/common/statistics.h"
#include "core/calib/chessboard.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "core/calib/intrinsics.h"
#include "core/calib/planar_target.h"
#include "core/common/error.h"

namespace panoptes::calib {

bool ChessboardOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  std::string inner;
  if (cols < 2) os << "cols = " << cols << " must be >= 2 inner corners";
  else if (rows < 2) os << "rows = " << rows << " must be >= 2 inner corners";
  else if (!refine.IsValid(&inner)) os << "refine." << inner;
  else if (!(max_board_residual_px > 0)) os << "max_board_residual_px = " << max_board_residual_px << " must be > 0";
  else if (!(board_residual_factor > 1)) os << "board_residual_factor = " << board_residual_factor << " must be > 1";
  else if (!(min_corner_fraction > 0.5 && min_corner_fraction <= 1)) os << "min_corner_fraction = " << min_corner_fraction << " must be in (0.5, 1]";
  else if (!(min_spread_fraction > 0 && min_spread_fraction <= 1)) os << "min_spread_fraction = " << min_spread_fraction << " must be in (0, 1]";
  else if (!(board_defect_fraction > 0 && board_defect_fraction <= 1)) os << "board_defect_fraction = " << board_defect_fraction << " must be in (0, 1]";
  else return true;
  if (why) *why = os.str();
  return false;
}

cv::Mat ToGray8(const cv::Mat& image, bool invert) {
  cv::Mat gray;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4) cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else gray = image;
  cv::Mat out;
  if (gray.depth() == CV_8U) {
    out = gray.clone();
  } else {
    cv::Mat f;
    gray.convertTo(f, CV_32F);
    std::vector<float> v(f.begin<float>(), f.end<float>());
    const float lo = float(QuantileInPlace(&v, 0.005));
    const float hi = std::max(float(QuantileInPlace(&v, 0.995)), lo + 1.0f);
    f.convertTo(out, CV_8U, 255.0 / (hi - lo), -255.0 * lo / (hi - lo));
  }
  if (invert) cv::bitwise_not(out, out);
  return out;
}

cv::Mat LocalContrastNormalised(const cv::Mat& gray8, double sigma_px) {
  cv::Mat f, mean, sq, out;
  gray8.convertTo(f, CV_32F);
  cv::GaussianBlur(f, mean, cv::Size(), sigma_px);
  f -= mean;
  cv::GaussianBlur(f.mul(f), sq, cv::Size(), sigma_px);
  cv::sqrt(sq, sq);
  sq += 1.0f;  // flat regions stay flat instead of amplifying noise
  cv::divide(f, sq, f);
  // +-2 local standard deviations span the 8 bits.
  f.convertTo(out, CV_8U, 255.0 / 4.0, 127.5);
  return out;
}

namespace {

// Residual of one corner under the board model of FitBoardImage. h: H row-major with h33 = 1
// (8), k: k1 k2 k3, c: centre (pixels).
struct BoardCornerResidual {
  double col, row, u, v, f;
  template <typename T>
  bool operator()(const T* h, const T* k, const T* c, T* r) const {
    const T X = T(col), Y = T(row);
    const T w = h[6] * X + h[7] * Y + T(1);
    if (!(w > T(1e-12))) return false;
    const T x = (h[0] * X + h[1] * Y + h[2]) / w, y = (h[3] * X + h[4] * Y + h[5]) / w;
    const T r2 = x * x + y * y;
    const T radial = T(1) + r2 * (k[0] + r2 * (k[1] + r2 * k[2]));
    r[0] = c[0] + T(f) * x * radial - T(u);
    r[1] = c[1] + T(f) * y * radial - T(v);
    return true;
  }
};

}  // namespace

BoardFit FitBoardImage(const std::vector<Eigen::Vector2d>& corners, int cols, int rows, int width, int height,
                       const std::vector<bool>* use) {
  PANOPTES_CHECK_EQ(corners.size(), size_t(cols) * rows);
  PANOPTES_CHECK_MSG(cols >= 2 && rows >= 2 && width > 0 && height > 0, cols << "x" << rows << " corners, " << width << "x" << height << " px");
  PANOPTES_CHECK(!use || use->size() == corners.size());
  auto used = [&](size_t i) { return !use || (*use)[i]; };
  BoardFit fit;
  const double f = 0.5 * std::hypot(width, height);
  double c[2] = {0.5 * (width - 1), 0.5 * (height - 1)};
  std::vector<Eigen::Vector3d> grid, grid_used;
  std::vector<Eigen::Vector2d> normalised;
  for (int r = 0; r < rows; ++r)
    for (int q = 0; q < cols; ++q) {
      const size_t i = size_t(r) * cols + q;
      grid.emplace_back(q, r, 0);
      if (!used(i)) continue;
      grid_used.emplace_back(q, r, 0);
      normalised.emplace_back((corners[i].x() - c[0]) / f, (corners[i].y() - c[1]) / f);
    }
  Eigen::Matrix3d H0;
  try {
    H0 = PlaneHomography(grid_used, normalised, "board fit");
  } catch (const InputError&) {  // corners that determine no homography fit no board
    return fit;
  }
  if (std::abs(H0(2, 2)) < 1e-12) return fit;
  double h[8], k[3] = {0, 0, 0};
  for (int i = 0; i < 8; ++i) h[i] = H0(i / 3, i % 3) / H0(2, 2);
  ceres::Problem problem;
  // Robust: one mislocated corner must not drag the model towards itself.
  for (size_t i = 0; i < corners.size(); ++i)
    if (used(i))
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BoardCornerResidual, 2, 8, 3, 2>(new BoardCornerResidual{
                                   grid[i].x(), grid[i].y(), corners[i].x(), corners[i].y(), f}),
                               new ceres::CauchyLoss(0.5), h, k, c);
  if (grid_used.size() < 12) problem.SetParameterBlockConstant(k);  // too few corners for the lens terms
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return fit;
  fit.converged = true;
  std::vector<double> used_residuals;
  for (size_t i = 0; i < corners.size(); ++i) {
    double r[2];
    if (!BoardCornerResidual{grid[i].x(), grid[i].y(), corners[i].x(), corners[i].y(), f}(h, k, c, r)) {
      fit.converged = false;
      return fit;
    }
    fit.residual_px.push_back(std::hypot(r[0], r[1]));
    if (!used(i)) continue;
    used_residuals.push_back(fit.residual_px.back());
    if (fit.worst_index < 0 || fit.residual_px.back() > fit.worst_px) fit.worst_px = fit.residual_px.back(), fit.worst_index = int(i);
  }
  fit.median_px = Median(std::move(used_residuals));
  return fit;
}

namespace {

// Area of the convex hull of the grid positions of the used corners (grid units).
double GridSpread(int cols, int rows, const std::vector<bool>& use) {
  std::vector<cv::Point2f> pts, hull;
  for (int i = 0; i < cols * rows; ++i)
    if (use[size_t(i)]) pts.emplace_back(float(i % cols), float(i / cols));
  if (pts.size() < 3) return 0;
  cv::convexHull(pts, hull);
  return cv::contourArea(hull);
}

// The sense in which the numbering turns at the board's centre: the sign of the cross product
// of the column and row directions in the image.
int Handedness(const std::vector<Eigen::Vector2d>& corners, int cols, int rows) {
  const int c = (cols - 1) / 2, r = (rows - 1) / 2;
  const Eigen::Vector2d o = corners[size_t(r) * cols + c];
  const Eigen::Vector2d dx = corners[size_t(r) * cols + c + 1] - o, dy = corners[size_t(r + 1) * cols + c] - o;
  return dx.x() * dy.y() - dx.y() * dy.x() >= 0 ? 1 : -1;
}

// The verdict on a refined grid: which corners the board model rejects (iterated: the model is
// refitted without them until the set is stable) and whether the view survives it.
struct GridVerdict {
  bool usable = false;
  std::vector<DroppedCorner> dropped;
  std::string problem;  // why not usable
};
GridVerdict JudgeGrid(const std::vector<Eigen::Vector2d>& pts, int width, int height, const ChessboardOptions& o) {
  GridVerdict v;
  const size_t n = pts.size();
  std::vector<bool> use(n, true);
  BoardFit fit;
  for (int iteration = 0; iteration < 4; ++iteration) {
    fit = FitBoardImage(pts, o.cols, o.rows, width, height, &use);
    if (!fit.converged) {
      v.problem = "corner grid does not fit a board seen through a lens (model fit failed)";
      return v;
    }
    const double threshold = std::max(o.max_board_residual_px, o.board_residual_factor * fit.median_px);
    std::vector<bool> next(n);
    for (size_t i = 0; i < n; ++i) next[i] = fit.residual_px[i] <= threshold;
    if (next == use) break;
    use = next;
  }
  const size_t kept = size_t(std::count(use.begin(), use.end(), true));
  std::ostringstream os;
  if (double(kept) < o.min_corner_fraction * double(n)) {
    os << "corner grid is inconsistent: " << n - kept << " of " << n << " corners are off the board model";
  } else if (GridSpread(o.cols, o.rows, use) < o.min_spread_fraction * double(o.cols - 1) * double(o.rows - 1)) {
    os << "corner grid is inconsistent: the corners that fit the board model span too little of it";
  } else {
    v.usable = true;
    for (size_t i = 0; i < n; ++i)
      if (!use[i]) v.dropped.push_back({int(i), fit.residual_px[i]});
    return v;
  }
  // Name the worst corner: the usual cause is one badly found corner or a swapped row.
  const auto worst = std::max_element(fit.residual_px.begin(), fit.residual_px.end()) - fit.residual_px.begin();
  os << " (worst: corner " << worst % o.cols << "," << worst / o.cols << " at " << fit.residual_px[size_t(worst)]
     << " px, median " << fit.median_px << " px)";
  v.problem = os.str();
  return v;
}


}  // namespace

ChessboardDetection DetectChessboard(const cv::Mat& image, const ChessboardOptions& options) {
  ChessboardDetection det;
  if (image.empty()) {
    det.message = "empty image";
    return det;
  }
  double lo = 0, hi = 0;
  cv::minMaxLoc(image.reshape(1), &lo, &hi);
  if (lo == hi) {  // no contrast, no board (a capped lens, a camera before its scene): no search
    det.message = "a uniform image (every pixel " + std::to_string(int(lo)) + ")";
    return det;
  }
  const cv::Size pattern(options.cols, options.rows);
  if (image.channels() >= 3) {
    cv::Mat planes[4];
    cv::split(image, planes);
    if (cv::norm(planes[0], planes[1], cv::NORM_INF) > 0 || cv::norm(planes[0], planes[2], cv::NORM_INF) > 0)
      det.warnings.push_back(std::to_string(image.channels()) +
                             "-channel image: detected on its luminance (a false-colour thermal export loses the radiometry; "
                             "record the raw single-channel frames where the camera allows)");
  }
  const cv::Mat gray = ToGray8(image, options.invert);
  // Raw intensities (not the stretched 8-bit view) keep the full precision of 16-bit data.
  const cv::Mat raw = image.channels() == 1 ? image : ToGray8(image, false);
  const double square_px = std::min(image.cols / double(options.cols + 1), image.rows / double(options.rows + 1));
  std::string last_problem;

  // One image the detector runs on: the requested polarity or its opposite, at some scale.
  // Returns true when it gives a usable grid (det is filled in).
  auto attempt = [&](const cv::Mat& g, bool opposite, double scale, int flags, const std::string& how) {
    std::vector<cv::Point2f> found;
    if (!cv::findChessboardCornersSB(g, pattern, found, flags)) return false;
    // The detector numbers the corners from the board's colour: on the opposite polarity it
    // starts from the other end (a 9x6 board inverted is the board turned 180 deg). Keep the
    // requested polarity's numbering, so that every camera of a rig numbers alike.
    if (opposite) std::reverse(found.begin(), found.end());
    std::vector<Eigen::Vector2d> pts;
    for (const auto& p : found) pts.emplace_back((p.x + 0.5) / scale - 0.5, (p.y + 0.5) / scale - 0.5);
    RefineCornersByEdgeLines(raw, options.cols, options.rows, &pts, options.refine);
    GridVerdict verdict = JudgeGrid(pts, image.cols, image.rows, options);
    if (!verdict.usable) {
      last_problem = verdict.problem;
      return false;
    }
    det.found = true;
    det.handedness = Handedness(pts, options.cols, options.rows);
    det.corners = std::move(pts);
    det.dropped = std::move(verdict.dropped);
    det.how = how + (opposite ? ", opposite polarity" : "") + ((flags & cv::CALIB_CB_EXHAUSTIVE) ? ", exhaustive" : "") +
              ((flags & cv::CALIB_CB_NORMALIZE_IMAGE) ? ", histogram-equalised" : "");
    return true;
  };
  auto inverse = [](const cv::Mat& g) {
    cv::Mat out;
    cv::bitwise_not(g, out);
    return out;
  };
  // The sector-based detector (Duda & Frese 2018) copes with blur, noise and strong distortion;
  // its accuracy option localises the corners, its exhaustive option searches harder; histogram
  // equalisation helps some images and washes out others, so it is tried on its own. Cheapest
  // first: the requested polarity, then the opposite (a board with a dark quiet zone, a heated
  // plate colder than its background), fast then exhaustive; then the image with its local
  // contrast normalised (low contrast, non-uniform heating, a bright sky); then both scaled up.
  const int kFast = cv::CALIB_CB_ACCURACY, kExhaustive = kFast | cv::CALIB_CB_EXHAUSTIVE,
            kEqualised = kExhaustive | cv::CALIB_CB_NORMALIZE_IMAGE;
  const cv::Mat flipped = inverse(gray);
  for (int flags : {kFast, kExhaustive, kEqualised})
    if (attempt(gray, false, 1, flags, "as given") || attempt(flipped, true, 1, flags, "as given")) return det;
  const cv::Mat normalised = LocalContrastNormalised(gray, 1.5 * square_px);
  if (attempt(normalised, false, 1, kExhaustive, "contrast-normalised") ||
      attempt(inverse(normalised), true, 1, kExhaustive, "contrast-normalised"))
    return det;
  // Last, scaled up 2x (a small or strongly foreshortened board: the detector wants squares of
  // some 20 px), where that stays within a 2-megapixel image.
  bool scaled = false;
  if (double(image.cols) * image.rows <= 0.5e6) {
    scaled = true;
    for (const auto& [g, how] : {std::pair<cv::Mat, std::string>{gray, "scaled 2x"}, {normalised, "contrast-normalised, scaled 2x"}}) {
      cv::Mat up;
      cv::resize(g, up, cv::Size(), 2, 2, cv::INTER_CUBIC);
      if (attempt(up, false, 2, kExhaustive, how) || attempt(inverse(up), true, 2, kExhaustive, how)) return det;
    }
  }
  std::ostringstream os;
  os << "no " << options.cols << "x" << options.rows << " chessboard found (either polarity, contrast-normalised"
     << (scaled ? ", scaled 2x)" : ")");
  if (!last_problem.empty()) os << "; " << last_problem;
  det.message = os.str();
  return det;
}

std::vector<Eigen::Vector3d> ChessboardObjectPoints(int cols, int rows, double square_m) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(size_t(cols) * rows);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) pts.emplace_back(c * square_m, r * square_m, 0.0);
  return pts;
}


BoardDetections DetectBoardViews(const std::vector<NamedImage>& images, const ChessboardOptions& options,
                                 double square_m) {
  std::vector<ChessboardDetection> dets(images.size());
  tbb::parallel_for(size_t(0), images.size(), [&](size_t i) { dets[i] = DetectChessboard(images[i].image, options); });

  BoardDetections out;
  // The numbering's sense: one board seen from its printed side turns one way in every view.
  int turns = 0;
  for (const auto& d : dets)
    if (d.found) turns += d.handedness;
  const int majority = turns >= 0 ? 1 : -1;
  // Board defects: corners that the per-view model rejects in many views.
  const int n = options.cols * options.rows;
  std::vector<std::vector<double>> flagged(static_cast<size_t>(n));
  int found = 0;
  for (const auto& d : dets) {
    if (!d.found || d.handedness != majority) continue;
    ++found;
    for (const auto& c : d.dropped) flagged[size_t(c.index)].push_back(c.residual_px);
  }
  std::vector<bool> defect(static_cast<size_t>(n), false);
  for (int i = 0; i < n; ++i) {
    auto& r = flagged[size_t(i)];
    if (int(r.size()) < 3 || double(r.size()) < options.board_defect_fraction * found) continue;
    defect[size_t(i)] = true;
    out.board_defects.push_back({i, int(r.size()), QuantileInPlace(&r, 0.5)});
  }

  const auto object = ChessboardObjectPoints(options.cols, options.rows, square_m);
  for (size_t i = 0; i < images.size(); ++i) {
    const auto& d = dets[i];
    const std::string& name = images[i].name;
    for (const auto& w : d.warnings) out.warnings.push_back(name + ": " + w);
    if (!d.found) {
      out.failures.push_back(name + ": " + d.message);
      continue;
    }
    if (d.handedness != majority) {
      out.failures.push_back(name + ": corner numbering is mirrored against the other views' (the grid turns the other way)");
      continue;
    }
    std::vector<bool> drop = defect;
    for (const auto& c : d.dropped) {
      drop[size_t(c.index)] = true;
      if (!defect[size_t(c.index)]) out.dropped_corners.push_back({name, c});
    }
    CalibrationView v{name, {}, {}};
    for (int k = 0; k < n; ++k)
      if (!drop[size_t(k)]) v.object_points.push_back(object[size_t(k)]), v.image_points.push_back(d.corners[size_t(k)]);
    out.views.push_back(std::move(v));
    out.source_index.push_back(int(i));
  }
  return out;
}

}  // namespace panoptes::calib
