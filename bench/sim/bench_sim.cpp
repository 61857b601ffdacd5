// Benchmarks of the sky simulator: truth computation (places + sensor model for every star)
// and rendering (detector renderer) per frame, for the example sensors of config/sensors.
// Run: build/bench/sim/bench_sim [--benchmark_filter=...]

#include <benchmark/benchmark.h>

#include <string>

#include "adapters/sim_output/sensor_file.hpp"
#include "core/common/units.hpp"
#include "core/image/opencv_interop.hpp"
#include "core/sim/sky_scene.hpp"
#include "core/sim/synthetic_sky.hpp"

namespace {

using namespace startrack;

sim::SensorDescription sensor(const std::string& name) {
  return sim_output::load_sensor_description(std::string(STARTRACK_SOURCE_DIR) +
                                             "/config/sensors/" + name + ".yaml");
}

sim::SceneSpec zenith_spec() {
  sim::SitePointing p;
  p.site = astro::make_site_deg(121.394, 38.522, 50.0, "bench");
  p.utc = astro::parse_utc_iso8601("2013-12-14T12:00:00Z", "bench");
  p.weather = astro::Weather{1013.25, 10.0, 0.5, 0.55};
  sim::SceneSpec spec;
  spec.pointing = p;
  spec.extras.false_stars = 2;
  spec.extras.missing_fraction = 0.1;
  return spec;
}

// Stars per square degree to V = limit (a mid-latitude field: ~ 10^(0.45 (V - 6)) * 0.1 for
// V 6..11 is the classic star-count slope).
double density_for(double magnitude_limit) {
  return 0.1 * std::pow(10.0, 0.45 * (magnitude_limit - 6.0)) * 2.5;
}

void BM_ComputeScene(benchmark::State& state, const std::string& name) {
  const sim::SensorDescription s = sensor(name);
  const auto stars =
      sim::synthetic_sky({density_for(s.optics.magnitude_limit), 0.0, s.optics.magnitude_limit, 1});
  const sim::SceneSpec spec = zenith_spec();
  std::size_t n = 0;
  for (auto _ : state) {
    const sim::SceneTruth truth = sim::compute_scene(s, spec, stars);
    n = truth.stars.size();
    benchmark::DoNotOptimize(truth.stars.data());
  }
  state.counters["stars"] = static_cast<double>(n);
}

void BM_RenderScene(benchmark::State& state, const std::string& name) {
  const sim::SensorDescription s = sensor(name);
  const auto stars =
      sim::synthetic_sky({density_for(s.optics.magnitude_limit), 0.0, s.optics.magnitude_limit, 1});
  const sim::SceneTruth truth = sim::compute_scene(s, zenith_spec(), stars);
  for (auto _ : state) {
    const cv::Mat frame = startrack::image::to_mat(sim::render_scene(s, truth));
    benchmark::DoNotOptimize(frame.data);
  }
  state.counters["stars"] = static_cast<double>(truth.stars.size());
}

BENCHMARK_CAPTURE(BM_ComputeScene, seed_2deg, std::string("seed-2deg"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ComputeScene, wide_10deg, std::string("wide-10deg"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ComputeScene, wide_20deg, std::string("wide-20deg"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderScene, seed_2deg, std::string("seed-2deg"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderScene, wide_20deg, std::string("wide-20deg"))
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
