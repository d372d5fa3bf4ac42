#include "core/pano/registration_monitor.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/common/error.h"

namespace panoptes::pano {
namespace {
constexpr size_t kMaxSeries = 20000;  // estimates kept per pair
}  // namespace

bool RegistrationMonitorOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(bound_arcmin > 0 && bound_arcmin < 1e4)) os << "the monitor's bound must be within (0, 1e4) arcmin";
  else if (!(std_ratio >= 1 && std_ratio < 1e3)) os << "the monitor's std ratio must be within [1, 1e3)";
  else if (frames < 1 || frames > 10000) os << "the monitor's frames must be within 1..10000";
  else if (min_tiles < 1 || min_tiles > 10000) os << "the monitor's min_tiles must be within 1..10000";
  else return true;
  *why = os.str();
  return false;
}

RegistrationMonitor::RegistrationMonitor(RegistrationMonitorOptions o) : o_(std::move(o)) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), "registration monitor", why);
}

std::optional<RegistrationWarning> RegistrationMonitor::Add(int64_t t_ns, const PairRegistration& reg, double arcmin_per_px) {
  Pair& p = pairs_[{reg.a, reg.b}];
  Estimate e{t_ns, int(reg.tiles.size()), std::nullopt, std::nullopt, false};
  if (reg.consistent_shift_px && reg.consistent_shift_std_px) {
    e.shift_arcmin = std::make_pair(reg.consistent_shift_px->x * arcmin_per_px, reg.consistent_shift_px->y * arcmin_per_px);
    e.std_arcmin = std::make_pair(reg.consistent_shift_std_px->x * arcmin_per_px, reg.consistent_shift_std_px->y * arcmin_per_px);
    const double shift = std::hypot(e.shift_arcmin->first, e.shift_arcmin->second);
    const double sd = std::max(e.std_arcmin->first, e.std_arcmin->second);
    e.beyond = e.tiles >= o_.min_tiles && shift > o_.bound_arcmin && sd <= o_.bound_arcmin / o_.std_ratio;
  }
  p.series.push_back(e);
  if (p.series.size() > kMaxSeries) p.series.erase(p.series.begin(), p.series.begin() + ptrdiff_t(kMaxSeries / 2));  // a live view's memory
  p.run = e.beyond ? p.run + 1 : 0;
  if (!e.beyond) p.warned = false;  // the episode is over
  if (p.run < o_.frames || p.warned) return std::nullopt;
  // Consistent: the episode's mean shift beyond the bound, and each estimate within the bound of it.
  RegistrationWarning w;
  w.a = reg.a, w.b = reg.b, w.t_ns = t_ns;
  const size_t first = p.series.size() - size_t(o_.frames);
  for (size_t k = first; k < p.series.size(); ++k)
    w.right_arcmin += p.series[k].shift_arcmin->first / o_.frames, w.down_arcmin += p.series[k].shift_arcmin->second / o_.frames;
  w.arcmin = std::hypot(w.right_arcmin, w.down_arcmin);
  bool consistent = w.arcmin > o_.bound_arcmin;
  for (size_t k = first; k < p.series.size(); ++k)
    consistent &= std::hypot(p.series[k].shift_arcmin->first - w.right_arcmin, p.series[k].shift_arcmin->second - w.down_arcmin) <= o_.bound_arcmin;
  if (!consistent) return std::nullopt;
  p.warned = true;
  std::ostringstream os;
  os.precision(3);
  os << reg.a << "-" << reg.b << ": " << reg.b << "'s layer lies " << w.arcmin << " arcmin from " << reg.a << "'s ("
     << std::abs(w.right_arcmin) << (w.right_arcmin >= 0 ? " right, " : " left, ") << std::abs(w.down_arcmin)
     << (w.down_arcmin >= 0 ? " down" : " up") << ") over the last " << o_.frames << " estimates, beyond the monitor's "
     << o_.bound_arcmin << " arcmin: the calibration of " << reg.a << " or " << reg.b << " has moved";
  w.message = os.str();
  warnings_.push_back(w);
  return w;
}

nlohmann::json RegistrationMonitor::ToJson() const {
  nlohmann::json j = {{"bound_arcmin", o_.bound_arcmin}, {"std_ratio", o_.std_ratio}, {"frames", o_.frames}, {"min_tiles", o_.min_tiles}};
  j["pairs"] = nlohmann::json::array();
  for (const auto& [ab, p] : pairs_) {
    nlohmann::json series = nlohmann::json::array();
    auto pair = [](const std::optional<std::pair<double, double>>& v) { return v ? nlohmann::json({v->first, v->second}) : nlohmann::json(nullptr); };
    for (const auto& e : p.series)
      series.push_back({{"t_ns", e.t_ns}, {"tiles", e.tiles}, {"shift_arcmin", pair(e.shift_arcmin)}, {"std_arcmin", pair(e.std_arcmin)}, {"beyond", e.beyond}});
    j["pairs"].push_back({{"a", ab.first}, {"b", ab.second}, {"series", series}});
  }
  j["warnings"] = nlohmann::json::array();
  for (const auto& w : warnings_)
    j["warnings"].push_back({{"a", w.a}, {"b", w.b}, {"t_ns", w.t_ns}, {"arcmin", w.arcmin}, {"right_arcmin", w.right_arcmin},
                             {"down_arcmin", w.down_arcmin}, {"message", w.message}});
  return j;
}

}  // namespace panoptes::pano
