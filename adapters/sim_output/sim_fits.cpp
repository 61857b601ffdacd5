#include "adapters/sim_output/sim_fits.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include "adapters/fits/image_io.hpp"
#include "core/astro/time_scales.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::sim_output {
namespace {

std::string fits_time(astro::TwoPartJd utc) {
  std::string s = astro::format_utc_iso8601(utc, 3);
  if (!s.empty() && s.back() == 'Z') s.pop_back();  // FITS DATE values carry no zone letter
  return s;
}

}  // namespace

void write_sim_fits(const std::filesystem::path& path, const image::Image& frame,
                    const sim::SensorDescription& sensor, const sim::SceneTruth& truth,
                    const std::string& truth_file_name) {
  if (frame.empty() || frame.type() == image::PixelType::kF32) {
    throw InputError("FITS file " + path.string() + ": frame must be 8- or 16-bit, one channel");
  }
  std::vector<adapters::FitsKeyword> k;
  const auto add = [&k](const char* name, std::variant<std::string, double, long long, bool> value,
                        const char* comment) {
    k.push_back({name, std::move(value), comment});
  };
  add("ORIGIN", std::string("startrack simulate"), "simulated frame with exact truth");
  add("INSTRUME", sensor.name, "sensor description");
  add("SIMSEED", static_cast<long long>(truth.seed & 0x7fffffffffffffffull), "simulation seed");
  add("TRUTHFIL", truth_file_name, "JSON sidecar with the whole truth");
  add("EXPTIME", truth.exposure_s, "[s] exposure time");
  if (truth.utc) {
    const astro::TwoPartJd start{truth.utc->jd1,
                                 truth.utc->jd2 - 0.5 * truth.exposure_s / kSecondsPerDay};
    add("TIMESYS", std::string("UTC"), "time scale of DATE-OBS, DATE-AVG");
    add("DATE-OBS", fits_time(start), "UTC start of exposure");
    add("DATE-AVG", fits_time(*truth.utc), "UTC mid-exposure (instant of the truth)");
    add("DUT1", truth.dut1_s, "[s] UT1 - UTC used");
  }
  if (truth.site) {
    add("OBSGEO-B", rad_to_deg(truth.site->latitude_rad), "[deg] geodetic latitude");
    add("OBSGEO-L", rad_to_deg(truth.site->longitude_rad), "[deg] east longitude");
    add("OBSGEO-H", truth.site->height_m, "[m] height above the WGS84 ellipsoid");
  }
  if (truth.weather) {
    add("PRESSURE", truth.weather->pressure_hpa, "[hPa] air pressure (0 = no refraction)");
    add("TEMPERAT", truth.weather->temperature_c, "[C] air temperature");
    add("RELHUM", truth.weather->relative_humidity, "relative humidity, 0..1");
    add("WAVELENG", truth.weather->wavelength_um, "[um] effective wavelength");
  }
  if (truth.base_angles) {
    add("BASEYAW", rad_to_deg(truth.base_angles->yaw_rad), "[deg] base yaw to local NED");
    add("BASEPIT", rad_to_deg(truth.base_angles->pitch_rad), "[deg] base pitch to NED");
    add("BASEROL", rad_to_deg(truth.base_angles->roll_rad), "[deg] base roll to NED");
  }
  add("EGAIN", sensor.detector.gain_e_per_adu, "[e-/ADU] gain");
  add("RDNOISE", sensor.detector.read_noise_e, "[e-] read noise");
  add("BIASADU", sensor.detector.bias_adu, "[ADU] bias offset");
  add("XPIXSZ", sensor.detector.pixel_pitch_um, "[um] pixel pitch");
  add("FOCALLEN", sensor.optics.focal_length_mm, "[mm] nominal focal length");
  const sim::LinearWcs& w = truth.wcs;
  add("WCSAXES", 2LL, "linear TAN WCS from the true model at the centre");
  add("CTYPE1", std::string("RA---TAN"), "gnomonic projection");
  add("CTYPE2", std::string("DEC--TAN"), "gnomonic projection");
  add("CUNIT1", std::string("deg"), "");
  add("CUNIT2", std::string("deg"), "");
  add("RADESYS", std::string("ICRS"), "");
  add("CRPIX1", w.crpix1, "reference pixel x, 1-based (x + 1)");
  add("CRPIX2", w.crpix2, "reference pixel y, 1-based (y + 1)");
  add("CRVAL1", w.crval1_deg, "[deg] RA of the reference pixel");
  add("CRVAL2", w.crval2_deg, "[deg] Dec of the reference pixel");
  add("CD1_1", w.cd1_1, "[deg/px]");
  add("CD1_2", w.cd1_2, "[deg/px]");
  add("CD2_1", w.cd2_1, "[deg/px]");
  add("CD2_2", w.cd2_2, "[deg/px]");
  // The extraction side's writer (adapters/fits): BITPIX 8 or 16 (BZERO 32768), first stored
  // row = y = 0, written to a temporary name and renamed.
  adapters::write_fits(path, frame.view(), k);
}

void write_quicklook_png(const std::filesystem::path& path, const image::Image& frame) {
  if (frame.empty() || frame.type() == image::PixelType::kF32) {
    throw InputError("PNG file " + path.string() + ": frame must be 8- or 16-bit, one channel");
  }
  // Histogram percentiles (exact for integer pixels).
  const bool eight_bit = frame.type() == image::PixelType::kU8;
  const int levels = eight_bit ? 256 : 65536;
  std::vector<std::size_t> histogram(static_cast<std::size_t>(levels), 0);
  const auto value = [&](int y, int x) -> int {
    return eight_bit ? frame.at<std::uint8_t>(y, x) : frame.at<std::uint16_t>(y, x);
  };
  for (int y = 0; y < frame.height_px(); ++y) {
    for (int x = 0; x < frame.width_px(); ++x) ++histogram[static_cast<std::size_t>(value(y, x))];
  }
  const auto percentile = [&](double fraction) {
    const auto target =
        static_cast<std::size_t>(fraction * static_cast<double>(frame.pixel_count()));
    std::size_t sum = 0;
    for (int v = 0; v < levels; ++v) {
      sum += histogram[static_cast<std::size_t>(v)];
      if (sum > target) return v;
    }
    return levels - 1;
  };
  const double black = percentile(0.5);
  const double white = std::max(black + 1.0, static_cast<double>(percentile(0.999)));
  image::Image out(frame.width_px(), frame.height_px(), image::PixelType::kU8);
  const double scale = 255.0 / (white - black);
  for (int y = 0; y < frame.height_px(); ++y) {
    for (int x = 0; x < frame.width_px(); ++x) {
      out.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(
          std::clamp(std::nearbyint((value(y, x) - black) * scale), 0.0, 255.0));
    }
  }
  adapters::write_png(path, out.view());  // throws InputError naming the file
}

}  // namespace startrack::sim_output
