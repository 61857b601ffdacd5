#pragma once
// Writes a simulated frame as FITS (through adapters/fits write_fits): 8-bit (BITPIX 8) or 16-bit
// unsigned (BITPIX 16, BZERO 32768) primary image, first stored row = row y = 0 of the frame (pixel
// convention of docs/conventions.md), with standard keywords:
//   DATE-OBS (UTC, start of exposure), DATE-AVG (mid-exposure, the instant of the truth),
//   TIMESYS, EXPTIME, OBSGEO-B/-L/-H (site, when known), weather (PRESSURE hPa, TEMPERAT C,
//   RELHUM fraction, WAVELENG um), detector (EGAIN, RDNOISE, BIASADU, XPIXSZ, FOCALLEN),
//   a linear TAN WCS (CTYPE, CRPIX 1-based, CRVAL, CD, RADESYS ICRS) linearised from the true
//   model at the detector centre, and the simulation's seed and truth sidecar name.

#include <filesystem>
#include <string>

#include "core/image/image.hpp"
#include "core/sim/sensor_description.hpp"
#include "core/sim/truth.hpp"

namespace startrack::sim_output {

// Writes `frame` (8- or 16-bit) to `path` (replaced if it exists). Throws InputError
// naming the file on any cfitsio error or an unsupported frame type.
void write_sim_fits(const std::filesystem::path& path, const image::Image& frame,
                    const sim::SensorDescription& sensor, const sim::SceneTruth& truth,
                    const std::string& truth_file_name);

// A quick-look PNG: 8 bit, linear stretch from the median (black) to the 99.9th percentile
// (white), so faint stars show. Throws InputError when it cannot be written.
void write_quicklook_png(const std::filesystem::path& path, const image::Image& frame);

}  // namespace startrack::sim_output
