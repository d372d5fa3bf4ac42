// Band radiometry: Planck's law for the thermal band, Lambertian reflection of sun and sky for
// the reflective bands. Radiance in W m^-2 sr^-1 integrated over the band.
#pragma once

#include <string>

#include <Eigen/Core>

#include "core/rig/band.h"

namespace panoptes::sim {

// The band enum is core's (core/rig/band.h), one definition everywhere.
using rig::Band;
using rig::BandFromName;
using rig::BandName;

// Planck spectral radiance, W m^-2 sr^-1 m^-1, at wavelength lambda_m and temperature T_K.
double PlanckSpectralRadiance(double lambda_m, double T_K);
// Blackbody radiance integrated over [lambda_lo, lambda_hi] (composite Simpson, 512 intervals:
// relative error < 1e-9 over 8–14 µm for 150–1000 K).
double BlackbodyBandRadiance(double T_K, double lambda_lo_m, double lambda_hi_m);

// LWIR band of the thermal cameras, 8–14 µm.
constexpr double kLwirLoM = 8e-6, kLwirHiM = 14e-6;
double LwirBlackbodyRadiance(double T_K);
// d(L)/dT of the LWIR band at T_K, W m^-2 sr^-1 K^-1 (converts NETD to radiance noise).
double LwirRadianceSlope(double T_K);

// Illumination of a render. Irradiances are band-integrated, W m^-2, on a surface facing the
// source. Defaults: clear-sky daylight, sun at 45° elevation.
struct Lighting {
  Eigen::Vector3d sun_direction_world{0.3, -0.5, -0.8};  // toward the sun (normalised on use)
  double sun_irradiance_vis = 450.0;    // 0.4–0.7 µm share of ~1000 W m^-2 direct sun
  double sky_irradiance_vis = 90.0;     // diffuse sky, visible band
  double sun_irradiance_swir = 250.0;   // 0.9–1.7 µm
  double sky_irradiance_swir = 30.0;
  double ambient_temperature_K = 293.15;  // surroundings reflected by the surfaces in LWIR
  double sky_temperature_K = 253.15;      // LWIR brightness temperature of rays that miss
  double sky_radiance_vis = 25.0;         // radiance of rays that miss, visible
  // The colour of the sky's radiance and of its diffuse light for a colour camera (linear RGB,
  // scaled to unit luminance so that the mono figures above hold): clear-sky blue.
  Eigen::Vector3d sky_rgb{0.62, 0.80, 1.0};
  double sky_radiance_swir = 8.0;         // radiance of rays that miss, SWIR
};

}  // namespace panoptes::sim
