// tiles_identity: the tiled extraction against the single pass on real files. For each
// image: extract_stars once on one thread, then in tiles (strips of 8, 64 and 256 rows) on
// two threads (daemon/pipeline/tile_helpers.hpp, as the daemon runs them); prints the star
// count and whether every star (position, errors, flux, SNR, FWHM, flags, shape test) and
// every count is bit-identical. Exit status 1 when any file differs.
//   build/bench/image/tiles_identity FILE... (FITS, PNG, TIFF, JPEG, PGM)
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <exception>
#include <mutex>
#include <thread>

#include "adapters/fits/image_io.hpp"
#include "core/image/extract.hpp"
#include "daemon/pipeline/tile_helpers.hpp"

namespace {

using startrack::image::ExtractionResult;
using startrack::image::Star;

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

bool identical(const ExtractionResult& a, const ExtractionResult& b) {
  if (a.stars.size() != b.stars.size() || a.components != b.components ||
      a.rejected_small != b.rejected_small || a.rejected_sharp != b.rejected_sharp ||
      a.rejected_elongated != b.rejected_elongated ||
      a.rejected_unmeasurable != b.rejected_unmeasurable || a.reason != b.reason) {
    return false;
  }
  for (std::size_t i = 0; i < a.stars.size(); ++i) {
    const Star &s = a.stars[i], &t = b.stars[i];
    const double u[] = {s.x_px,     s.y_px,           s.x_err_px,   s.y_err_px,
                        s.flux_adu, s.flux_err_adu,   s.snr,        s.fwhm_px,
                        s.peak_adu, s.background_adu, s.elongation, s.psf_over_pixel_chi2};
    const double v[] = {t.x_px,     t.y_px,           t.x_err_px,   t.y_err_px,
                        t.flux_adu, t.flux_err_adu,   t.snr,        t.fwhm_px,
                        t.peak_adu, t.background_adu, t.elongation, t.psf_over_pixel_chi2};
    for (std::size_t k = 0; k < std::size(u); ++k) {
      if (!same_bits(u[k], v[k])) return false;
    }
    if (s.flags != t.flags || s.area_px != t.area_px) return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::mutex m;
  std::condition_variable wake;
  bool stop = false;
  startrack::daemon::TileHelpers helpers([&] {
    { std::lock_guard lock(m); }
    wake.notify_all();
  });
  std::thread helper([&] {
    std::unique_lock lock(m);
    while (true) {
      wake.wait(lock, [&] { return stop || helpers.pending(); });
      if (stop) return;
      lock.unlock();
      helpers.help();
      lock.lock();
    }
  });
  int differing = 0, files = 0;
  for (int i = 1; i < argc; ++i) {
    try {
      const startrack::adapters::LoadedImage loaded = startrack::adapters::read_image(argv[i]);
      startrack::image::ExtractOptions options;
      options.bit_depth = loaded.bit_depth == 32 ? 0 : loaded.bit_depth;
      const auto view = startrack::image::view_of(loaded.pixels);
      const ExtractionResult single = startrack::image::extract_stars(view, options);
      bool same = true;
      for (const int rows : {8, 64, 256}) {
        options.tile_rows_px = rows;
        same = same &&
               identical(startrack::image::extract_stars(view, options, helpers.runner()), single);
      }
      ++files;
      differing += same ? 0 : 1;
      std::printf("%-60s %5d x %-5d %3zu stars  %s\n", argv[i], view.width_px, view.height_px,
                  single.stars.size(), same ? "identical" : "DIFFERENT");
    } catch (const std::exception& e) {
      std::printf("%-60s not read: %s\n", argv[i], e.what());
    }
  }
  {
    std::lock_guard lock(m);
    stop = true;
  }
  wake.notify_all();
  helper.join();
  std::printf("%d files, %d identical, %d different\n", files, files - differing, differing);
  return differing == 0 ? 0 : 1;
}
