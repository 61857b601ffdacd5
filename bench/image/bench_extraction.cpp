// bench_extraction: Google Benchmark of extract_stars per frame, for 1024^2, 2048^2 and
// 4096^2 frames, 8 and 16 bit, with 20, 200 and 2000 stars (random positions, fluxes
// log-uniform from SNR ~10 to saturation), PSF sigma 1 px, sky 50 e-/px, read noise 5 e-.
// BM_ExtractTiled: the same frames in tiles (detection strips of 256 rows, one piece per
// star) on the daemon's mechanism (daemon/pipeline/tile_helpers.hpp: the calling thread
// plus `threads - 1` helper threads that wait to be woken, as the pipeline's idle workers
// do); it checks that the stars are the single pass's, and aborts if not.
// BM_Background: the background mesh alone (core/image/background.hpp), its rows of cells
// on the same mechanism (threads 1: the calling thread alone, no runner); it checks that
// the map is the single pass's, every pixel's level and noise bit for bit, and aborts if not.
//   bench_extraction [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <bit>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <thread>
#include <tuple>
#include <vector>

#include "core/image/extract.hpp"
#include "core/image/opencv_interop.hpp"
#include "core/sim/detector.hpp"
#include "daemon/pipeline/tile_helpers.hpp"

namespace {

using startrack::sim::DetectorSpec;
using startrack::sim::PointSource;

const cv::Mat& frame_for(int size_px, int bits, int stars) {
  static std::map<std::tuple<int, int, int>, cv::Mat> cache;
  auto key = std::make_tuple(size_px, bits, stars);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  DetectorSpec d;
  d.width_px = d.height_px = size_px;
  d.pixel_pitch_um = 5.5;
  d.bit_depth = bits;
  d.gain_e_per_adu = bits == 8 ? 8.0 : 2.0;
  d.read_noise_e = 5.0;
  d.full_well_e = 30000.0;
  d.bias_adu = bits == 8 ? 10.0 : 100.0;
  d.psf_sigma_px = 1.0;
  std::mt19937_64 rng(static_cast<std::uint64_t>(size_px * 31 + bits * 7 + stars));
  std::uniform_real_distribution<double> pos(4.0, size_px - 5.0),
      log_flux(std::log(800.0), std::log(2e5));
  std::vector<PointSource> sources;
  for (int k = 0; k < stars; ++k) sources.push_back({pos(rng), pos(rng), std::exp(log_flux(rng))});
  startrack::sim::ExposureSpec exposure;
  exposure.sky_e_per_px = 50.0;
  exposure.seed = rng();
  return cache
      .emplace(key, startrack::image::to_mat(startrack::sim::render_frame(d, sources, exposure)))
      .first->second;
}

void BM_Extract(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const int bits = static_cast<int>(state.range(1));
  const int stars = static_cast<int>(state.range(2));
  const cv::Mat& frame = frame_for(size, bits, stars);
  startrack::image::ExtractOptions options;
  options.bit_depth = bits;
  std::size_t found = 0;
  for (auto _ : state) {
    auto result = startrack::image::extract_stars(startrack::image::view_of(frame), options);
    found = result.stars.size();
    benchmark::DoNotOptimize(result);
  }
  state.counters["stars_found"] = static_cast<double>(found);
  state.counters["Mpix/s"] = benchmark::Counter(static_cast<double>(size) * size * 1e-6,
                                                benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_Extract)
    ->ArgNames({"size", "bits", "stars"})
    ->ArgsProduct({{1024, 2048, 4096}, {8, 16}, {20, 200, 2000}})
    ->Unit(benchmark::kMillisecond);

// `threads - 1` helper threads serving a TileHelpers, asleep until a job is posted (the
// pipeline's idle workers, without the frame queue).
class HelperThreads {
 public:
  explicit HelperThreads(int threads) {
    for (int t = 1; t < threads; ++t) {
      threads_.emplace_back([this] {
        std::unique_lock lock(mutex_);
        while (true) {
          wake_.wait(lock, [&] { return stopping_ || helpers_.pending(); });
          if (stopping_) return;
          lock.unlock();
          helpers_.help();
          lock.lock();
        }
      });
    }
  }
  ~HelperThreads() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  startrack::image::TileRunner runner() { return helpers_.runner(); }

 private:
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  startrack::daemon::TileHelpers helpers_{[this] {
    { std::lock_guard lock(mutex_); }
    wake_.notify_all();
  }};
  std::vector<std::thread> threads_;
};

bool same_stars(const startrack::image::ExtractionResult& a,
                const startrack::image::ExtractionResult& b) {
  if (a.stars.size() != b.stars.size() || a.components != b.components) return false;
  for (std::size_t i = 0; i < a.stars.size(); ++i) {
    const auto &s = a.stars[i], &t = b.stars[i];
    if (std::memcmp(&s.x_px, &t.x_px, sizeof s.x_px) != 0 ||
        std::memcmp(&s.y_px, &t.y_px, sizeof s.y_px) != 0 ||
        std::memcmp(&s.flux_adu, &t.flux_adu, sizeof s.flux_adu) != 0 || s.flags != t.flags) {
      return false;
    }
  }
  return true;
}

void BM_ExtractTiled(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const int bits = static_cast<int>(state.range(1));
  const int stars = static_cast<int>(state.range(2));
  const int threads = static_cast<int>(state.range(3));
  const cv::Mat& frame = frame_for(size, bits, stars);
  startrack::image::ExtractOptions options;
  options.bit_depth = bits;
  const auto view = startrack::image::view_of(frame);
  const auto single = startrack::image::extract_stars(view, options);
  HelperThreads pool(threads);
  const startrack::image::TileRunner runner = pool.runner();
  std::size_t found = 0;
  for (auto _ : state) {
    auto result = startrack::image::extract_stars(view, options, runner);
    found = result.stars.size();
    if (!same_stars(result, single)) {
      std::fprintf(stderr, "bench_extraction: tiled stars differ from the single pass\n");
      std::abort();
    }
    benchmark::DoNotOptimize(result);
  }
  state.counters["stars_found"] = static_cast<double>(found);
  state.counters["Mpix/s"] = benchmark::Counter(static_cast<double>(size) * size * 1e-6,
                                                benchmark::Counter::kIsIterationInvariantRate);
}

// Every pixel's level and noise, and the mesh's counts, bit for bit.
bool same_map(const startrack::image::BackgroundMap& a, const startrack::image::BackgroundMap& b,
              int width_px, int height_px) {
  if (a.cells_x() != b.cells_x() || a.cells_y() != b.cells_y() ||
      a.empty_cells() != b.empty_cells() ||
      std::bit_cast<std::uint32_t>(a.median_level()) !=
          std::bit_cast<std::uint32_t>(b.median_level()) ||
      std::bit_cast<std::uint32_t>(a.median_noise()) !=
          std::bit_cast<std::uint32_t>(b.median_noise())) {
    return false;
  }
  const auto n = static_cast<std::size_t>(width_px);
  std::vector<float> la(n), na(n), lb(n), nb(n);
  for (int y = 0; y < height_px; ++y) {
    a.fill_row(y, la.data(), na.data());
    b.fill_row(y, lb.data(), nb.data());
    if (std::memcmp(la.data(), lb.data(), n * sizeof(float)) != 0 ||
        std::memcmp(na.data(), nb.data(), n * sizeof(float)) != 0) {
      return false;
    }
  }
  return true;
}

void BM_Background(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const int bits = static_cast<int>(state.range(1));
  const int threads = static_cast<int>(state.range(2));
  const cv::Mat& frame = frame_for(size, bits, 20);
  const auto view = startrack::image::view_of(frame);
  const auto single = startrack::image::estimate_background(view);
  HelperThreads pool(threads);
  const startrack::image::TileRunner runner =
      threads > 1 ? pool.runner() : startrack::image::TileRunner{};
  if (!same_map(startrack::image::estimate_background(view, {}, runner), single, size, size)) {
    std::fprintf(stderr, "bench_extraction: the banded background differs from the single pass\n");
    std::abort();
  }
  for (auto _ : state) {
    auto map = startrack::image::estimate_background(view, {}, runner);
    benchmark::DoNotOptimize(map);
  }
  state.counters["Mpix/s"] = benchmark::Counter(static_cast<double>(size) * size * 1e-6,
                                                benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_Background)
    ->ArgNames({"size", "bits", "threads"})
    ->ArgsProduct({{1024, 2048, 4096}, {8, 16}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK(BM_ExtractTiled)
    ->ArgNames({"size", "bits", "stars", "threads"})
    ->ArgsProduct({{1024, 2048, 4096}, {8, 16}, {20, 200, 2000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
