#include "sim/rangefinder.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "core/common/counter_rng.h"
#include "core/common/error.h"

namespace panoptes::sim {

bool RangefinderModel::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(range_min_m > 0 && range_max_m > range_min_m)) os << "range [" << range_min_m << ", " << range_max_m << "] m must be 0 < min < max";
  else if (!(noise_sigma_m >= 0)) os << "noise_sigma_m = " << noise_sigma_m << " must be >= 0";
  else if (!(divergence_rad >= 0 && divergence_rad < 0.1)) os << "divergence_rad = " << divergence_rad << " must be in [0, 0.1)";
  else if (spot_rings < 0 || spot_rings > 16) os << "spot_rings = " << spot_rings << " must be in 0..16";
  else if (!(min_return_fraction > 0 && min_return_fraction <= 1)) os << "min_return_fraction = " << min_return_fraction << " must be in (0, 1]";
  else return true;
  if (why) *why = os.str();
  return false;
}

rig::RangeReading MeasureRange(const EmbreeScene& scene, const geometry::Pose& T_world_lrf, const RangefinderModel& m,
                               uint64_t seed, uint64_t index, int64_t t_ns, const std::string& sensor,
                               RangefinderTruth* truth) {
  std::string why;
  PANOPTES_CHECK_MSG(m.IsValid(&why), why);
  rig::RangeReading reading;
  reading.t_ns = t_ns;
  reading.sensor = sensor;
  const Eigen::Vector3f org = T_world_lrf.translation().cast<float>();
  const Eigen::Matrix3d R = T_world_lrf.linear();
  // The spot: the centre ray and rings at (k / rings) of the half divergence; each ray carries
  // the energy of its annulus (a uniform top-hat spot).
  const int rings = m.divergence_rad > 0 ? m.spot_rings : 0;
  double energy_total = 0, energy_back = 0, weight = 0, weighted = 0, centre = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k <= rings; ++k) {
    const int rays = k == 0 ? 1 : 8;
    const double theta = rings ? 0.5 * m.divergence_rad * k / rings : 0;
    // Annulus area around ring k (ring 0: the central disc) as its energy.
    const double r_in = rings ? std::max(0.0, (k - 0.5) / rings) : 0, r_out = rings ? std::min(1.0, (k + 0.5) / rings) : 1;
    const double energy = (r_out * r_out - r_in * r_in) / rays;
    for (int j = 0; j < rays; ++j) {
      const double phi = 2 * M_PI * (j + 0.5 * (k % 2)) / rays;
      const Eigen::Vector3d d_lrf(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      const Eigen::Vector3f dir = (R * d_lrf).normalized().cast<float>();
      energy_total += energy;
      SurfaceHit hit;
      if (!scene.Intersect(org, dir, 0.0f, float(m.range_max_m * 1.5), &hit)) continue;
      if (k == 0) centre = hit.t;
      if (hit.t < m.range_min_m || hit.t > m.range_max_m) continue;
      // Returned energy of a Lambertian surface: cos(incidence) / t^2 (the aperture's solid angle).
      const double cos_inc = std::abs(double(hit.normal.dot(dir)));
      const double back = energy * cos_inc / (double(hit.t) * double(hit.t));
      energy_back += energy;
      weight += back;
      weighted += back * hit.t;
    }
  }
  const double fraction = energy_total > 0 ? energy_back / energy_total : 0;
  if (truth) {
    truth->centre_range_m = centre;
    truth->returned_fraction = fraction;
  }
  if (fraction < m.min_return_fraction || weight <= 0) return reading;  // no return: valid = false
  const double mean = weighted / weight;
  const CounterRng rng(seed, CounterRng::StreamId(sensor + "/range_noise"));
  reading.range_m = mean + m.noise_sigma_m * rng.Normal(index);
  reading.valid = reading.range_m >= m.range_min_m && reading.range_m <= m.range_max_m;
  if (!reading.valid) reading.range_m = 0;
  return reading;
}

}  // namespace panoptes::sim
