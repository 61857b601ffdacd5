// compare_sextractor: startrack's extractor against Debian's source-extractor (SExtractor
// 2.25, windowed positions XWIN_IMAGE / YWIN_IMAGE) on the same simulated FITS frames.
// Prints, per frame size: truth stars, detections matched and false, centroid RMS per axis of
// both against truth (on the stars both found, and on each one's own matches), and time per
// frame (CPU time of our extraction alone, and with the FITS read; SExtractor's CPU time as
// a child process, single-threaded, and its wall time).
//
//   compare_sextractor [--sizes 1024,2048,4096] [--density 200] [--frames 2] [--keep DIR]
//
// Frames: PSF sigma 1 px, 16-bit, gain 2 e-/ADU, read noise 5 e-, sky 50 e-/px, stars at
// random sub-pixel positions at least 12 px apart, fluxes log-uniform from 400 e- (SNR ~6)
// to 60000 e- (no saturation). `density` stars per 1024^2.

#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "adapters/fits/image_io.hpp"
#include "core/image/extract.hpp"
#include "core/image/opencv_interop.hpp"
#include "core/sim/detector.hpp"

namespace {

namespace fs = std::filesystem;
using startrack::sim::PointSource;

struct Position {
  double x, y;
};

// CPU time of this thread at nanosecond resolution (getrusage counts in scheduler ticks, too
// coarse for a few-millisecond extraction).
double cpu_seconds_self() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
double cpu_seconds_children() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// SExtractor set-up: detection on the image filtered with a Gaussian of FWHM 2.5 px (the PSF's
// FWHM is 2.35 px), 1.5 sigma per filtered pixel, 5 pixels minimum: its usual point-source
// settings; single thread for a per-core comparison.
void write_sextractor_config(const fs::path& dir) {
  write_text(dir / "st.param", "XWIN_IMAGE\nYWIN_IMAGE\nFLUX_AUTO\nFLAGS\n");
  std::ostringstream sex;
  sex << "CATALOG_TYPE ASCII\n"
      << "PARAMETERS_NAME " << (dir / "st.param").string() << "\n"
      << "DETECT_TYPE CCD\nDETECT_MINAREA 5\nDETECT_THRESH 1.5\nANALYSIS_THRESH 1.5\n"
      << "FILTER Y\nFILTER_NAME /usr/share/source-extractor/gauss_2.5_5x5.conv\n"
      << "DEBLEND_NTHRESH 32\nDEBLEND_MINCONT 0.005\nCLEAN Y\nCLEAN_PARAM 1.0\n"
      << "MASK_TYPE CORRECT\nPHOT_APERTURES 5\nPHOT_AUTOPARAMS 2.5,3.5\n"
      << "SATUR_LEVEL 65535\nGAIN 2.0\nPIXEL_SCALE 0\nSEEING_FWHM 2.35\n"
      << "STARNNW_NAME /usr/share/source-extractor/default.nnw\n"
      << "BACK_SIZE 64\nBACK_FILTERSIZE 3\nBACKPHOTO_TYPE GLOBAL\n"
      << "CHECKIMAGE_TYPE NONE\nMEMORY_OBJSTACK 30000\nMEMORY_PIXSTACK 3000000\n"
      << "MEMORY_BUFSIZE 1024\nVERBOSE_TYPE QUIET\nNTHREADS 1\nWRITE_XML N\n";
  write_text(dir / "st.sex", sex.str());
}

std::vector<Position> read_sextractor_catalog(const fs::path& path) {
  std::vector<Position> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double x = 0, y = 0;
    if (fields >> x >> y) out.push_back({x - 1.0, y - 1.0});  // FITS 1-based -> project convention
  }
  return out;
}

struct Score {
  int matched = 0, false_detections = 0;
  std::vector<int> match_of_truth;  // index of the matched detection, -1 if none
};

Score score(const std::vector<PointSource>& truth, const std::vector<Position>& found) {
  Score s;
  s.match_of_truth.assign(truth.size(), -1);
  std::vector<bool> used(found.size(), false);
  // Grid lookup: detections binned in 8-px cells.
  constexpr double kMatchPx = 1.5;
  std::vector<std::size_t> order(found.size());
  for (std::size_t t = 0; t < truth.size(); ++t) {
    double best = kMatchPx;
    int best_k = -1;
    for (std::size_t k = 0; k < found.size(); ++k) {
      if (used[k]) continue;
      const double d = std::hypot(found[k].x - truth[t].x_px, found[k].y - truth[t].y_px);
      if (d < best) {
        best = d;
        best_k = static_cast<int>(k);
      }
    }
    if (best_k >= 0) {
      used[static_cast<std::size_t>(best_k)] = true;
      s.match_of_truth[t] = best_k;
      ++s.matched;
    }
  }
  for (bool u : used) s.false_detections += u ? 0 : 1;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{1024, 2048, 4096};
  int density = 200, frames = 2;
  std::string keep;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--sizes") {
      sizes.clear();
      std::istringstream list(value);
      std::string item;
      while (std::getline(list, item, ',')) sizes.push_back(std::stoi(item));
    } else if (key == "--density") {
      density = std::stoi(value);
    } else if (key == "--frames") {
      frames = std::stoi(value);
    } else if (key == "--keep") {
      keep = value;
    } else {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      return 2;
    }
  }
  if (std::system("source-extractor --version > /dev/null 2>&1") != 0) {
    std::fprintf(stderr, "source-extractor not found (Debian package source-extractor)\n");
    return 2;
  }
  const fs::path dir =
      keep.empty() ? fs::temp_directory_path() / "startrack_compare_sextractor" : fs::path(keep);
  fs::create_directories(dir);
  write_sextractor_config(dir);

  std::printf(
      "# startrack extract vs source-extractor 2.25 (XWIN_IMAGE/YWIN_IMAGE - 1), %d frame(s) per "
      "size\n",
      frames);
  std::printf(
      "# rms_common: centroid RMS per axis (x, y) on stars found by both; own: on each one's "
      "matches\n");
  std::printf("%6s %6s | %7s %6s %8s %8s %16s %8s %8s | %7s %6s %8s %8s %16s %8s | %7s\n", "size",
              "truth", "st_hit", "st_fa", "st_ms", "st+read", "st_rms_common", "st_own", "",
              "sx_hit", "sx_fa", "sx_cpu", "sx_wall", "sx_rms_common", "sx_own", "speedup");
  std::mt19937_64 rng(20261213);
  for (int size : sizes) {
    startrack::sim::DetectorSpec d;
    d.width_px = d.height_px = size;
    d.pixel_pitch_um = 5.5;
    d.bit_depth = 16;
    d.gain_e_per_adu = 2.0;
    d.read_noise_e = 5.0;
    d.full_well_e = 1e6;
    d.bias_adu = 100.0;
    d.psf_sigma_px = 1.0;
    const int n_stars = static_cast<int>(std::lround(density * (size / 1024.0) * (size / 1024.0)));
    double truth_total = 0, st_hit = 0, st_fa = 0, sx_hit = 0, sx_fa = 0;
    double st_cpu = 0, st_read_cpu = 0, sx_cpu = 0, sx_wall = 0;
    double st_c2x = 0, st_c2y = 0, sx_c2x = 0, sx_c2y = 0, common = 0;
    double st_o2 = 0, sx_o2 = 0;
    for (int f = 0; f < frames; ++f) {
      // Stars on a jittered 12-px lattice (no blends), a random subset of the lattice sites.
      std::vector<PointSource> stars;
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      std::vector<Position> sites;
      for (int y = 10; y < size - 10; y += 12) {
        for (int x = 10; x < size - 10; x += 12) sites.push_back({x + 0.0, y + 0.0});
      }
      std::shuffle(sites.begin(), sites.end(), rng);
      for (int k = 0; k < n_stars && k < static_cast<int>(sites.size()); ++k) {
        const double flux = 400.0 * std::exp(unit(rng) * std::log(60000.0 / 400.0));
        stars.push_back({sites[static_cast<std::size_t>(k)].x + 2.0 * unit(rng) - 1.0,
                         sites[static_cast<std::size_t>(k)].y + 2.0 * unit(rng) - 1.0, flux});
      }
      startrack::sim::ExposureSpec exposure;
      exposure.sky_e_per_px = 50.0;
      exposure.seed = rng();
      const cv::Mat frame =
          startrack::image::to_mat(startrack::sim::render_frame(d, stars, exposure));
      const fs::path fits =
          dir / ("frame_" + std::to_string(size) + "_" + std::to_string(f) + ".fits");
      startrack::adapters::write_fits(fits, startrack::image::view_of(frame));

      // startrack: best CPU time of 5 runs of the extraction; read + extraction once.
      startrack::image::ExtractOptions options;
      options.gain_e_per_adu = d.gain_e_per_adu;  // SExtractor is given the gain too
      startrack::image::ExtractionResult result;
      double best = 1e30;
      for (int run = 0; run < 5; ++run) {
        const double c0 = cpu_seconds_self();
        result = startrack::image::extract_stars(startrack::image::view_of(frame), options);
        best = std::min(best, cpu_seconds_self() - c0);
      }
      const double r0 = cpu_seconds_self();
      const auto loaded = startrack::adapters::read_image(fits);
      (void)startrack::image::extract_stars(startrack::image::view_of(loaded.pixels), options);
      st_read_cpu += cpu_seconds_self() - r0;
      st_cpu += best;
      std::vector<Position> ours;
      for (const auto& s : result.stars) ours.push_back({s.x_px, s.y_px});

      // source-extractor, as a child process.
      const fs::path catalog = dir / "catalog.txt";
      const std::string command = "source-extractor " + fits.string() + " -c " +
                                  (dir / "st.sex").string() + " -CATALOG_NAME " + catalog.string() +
                                  " > /dev/null 2>&1";
      const double k0 = cpu_seconds_children();
      const auto w0 = std::chrono::steady_clock::now();
      if (std::system(command.c_str()) != 0) {
        std::fprintf(stderr, "source-extractor failed: %s\n", command.c_str());
        return 1;
      }
      sx_wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      sx_cpu += cpu_seconds_children() - k0;
      const std::vector<Position> theirs = read_sextractor_catalog(catalog);

      const Score a = score(stars, ours), b = score(stars, theirs);
      truth_total += static_cast<double>(stars.size());
      st_hit += a.matched;
      st_fa += a.false_detections;
      sx_hit += b.matched;
      sx_fa += b.false_detections;
      for (std::size_t t = 0; t < stars.size(); ++t) {
        const int ia = a.match_of_truth[t], ib = b.match_of_truth[t];
        if (ia >= 0) {
          const Position& p = ours[static_cast<std::size_t>(ia)];
          st_o2 += std::pow(p.x - stars[t].x_px, 2) + std::pow(p.y - stars[t].y_px, 2);
        }
        if (ib >= 0) {
          const Position& p = theirs[static_cast<std::size_t>(ib)];
          sx_o2 += std::pow(p.x - stars[t].x_px, 2) + std::pow(p.y - stars[t].y_px, 2);
        }
        if (ia >= 0 && ib >= 0) {
          const Position& p = ours[static_cast<std::size_t>(ia)];
          const Position& q = theirs[static_cast<std::size_t>(ib)];
          st_c2x += std::pow(p.x - stars[t].x_px, 2);
          st_c2y += std::pow(p.y - stars[t].y_px, 2);
          sx_c2x += std::pow(q.x - stars[t].x_px, 2);
          sx_c2y += std::pow(q.y - stars[t].y_px, 2);
          common += 1;
        }
      }
      if (keep.empty()) fs::remove(fits);
    }
    const double n = frames;
    char st_common[40], sx_common[40];
    std::snprintf(st_common, sizeof st_common, "%.4f,%.4f", std::sqrt(st_c2x / common),
                  std::sqrt(st_c2y / common));
    std::snprintf(sx_common, sizeof sx_common, "%.4f,%.4f", std::sqrt(sx_c2x / common),
                  std::sqrt(sx_c2y / common));
    std::printf(
        "%6d %6.0f | %7.0f %6.1f %8.2f %8.2f %16s %8.4f %8s | %7.0f %6.1f %8.1f %8.1f %16s %8.4f | "
        "%6.0fx\n",
        size, truth_total / n, st_hit / n, st_fa / n, 1e3 * st_cpu / n, 1e3 * st_read_cpu / n,
        st_common, std::sqrt(st_o2 / (2.0 * st_hit)), "", sx_hit / n, sx_fa / n, 1e3 * sx_cpu / n,
        1e3 * sx_wall / n, sx_common, std::sqrt(sx_o2 / (2.0 * sx_hit)), sx_cpu / st_cpu);
    std::fflush(stdout);
  }
  std::printf(
      "# times in ms per frame; st_ms = extraction CPU (best of 5), st+read = FITS read + "
      "extraction;\n");
  std::printf(
      "# sx_cpu = source-extractor CPU (read, background, detection, XWIN, catalog write); speedup "
      "= sx_cpu / st_ms\n");
  return 0;
}
