#include "daemon/service/pixel_correction_keeper.hpp"

#include <spdlog/spdlog.h>

#include <memory>
#include <optional>

#include "adapters/fits/calibration_frame_io.hpp"
#include "core/common/input_error.hpp"
#include "daemon/service/fixed_pattern_file.hpp"

namespace startrack::daemon {

namespace {

image::FixedPatternOptions map_options(const FixedPatternSettings& s) {
  image::FixedPatternOptions o;
  o.threshold_sigma = s.threshold_sigma;
  o.min_excess_adu = s.min_excess_adu;
  o.time_constant_frames = s.time_constant_frames;
  return o;
}

}  // namespace

PixelCorrectionKeeper::PixelCorrectionKeeper(const PixelCorrectionSettings& settings,
                                             solve::SolveSession& session)
    : settings_(settings), session_(session) {
  if (settings.dark_frame || settings.flat_frame) {
    auto dark_flat = std::make_shared<const image::DarkFlat>(
        adapters::read_dark_flat(settings.dark_frame, settings.flat_frame));
    spdlog::info("pixel correction: dark frame {}, flat frame {} ({} x {} px)",
                 settings.dark_frame ? settings.dark_frame->string() : "none",
                 settings.flat_frame ? settings.flat_frame->string() : "none", dark_flat->width_px,
                 dark_flat->height_px);
    session.set_dark_flat(std::move(dark_flat));
  }
  const FixedPatternSettings& f = settings.fixed_pattern;
  if (!f.learn) return;
  solve::FixedPatternLearning learning;
  learning.map = map_options(f);
  learning.learn_every_frames = f.learn_every_frames;
  learning.min_motion_px = f.min_motion_px;
  std::optional<image::FixedPatternMap> initial;
  try {
    initial = read_fixed_pattern_file(f.file, learning.map);
    if (initial) {
      spdlog::info("fixed-pattern map {}: {} x {} px, {} frames fed, {} pixels flagged",
                   f.file.string(), initial->width_px(), initial->height_px(),
                   initial->frames_fed(), initial->flagged_count());
    } else {
      spdlog::info("fixed-pattern map {}: none yet, learning a new one", f.file.string());
    }
  } catch (const InputError& e) {
    spdlog::warn("{}; not used: learning a new map from the frames (rebuilt in {})", e.what(),
                 f.file.string());
  }
  session.enable_fixed_pattern(learning, std::move(initial));
  next_save_ = std::chrono::steady_clock::now() +
               std::chrono::milliseconds(static_cast<long long>(1000.0 * f.save_period_s));
}

void PixelCorrectionKeeper::tick(std::chrono::steady_clock::time_point now) {
  if (!settings_.fixed_pattern.learn || now < next_save_) return;
  next_save_ = now + std::chrono::milliseconds(
                         static_cast<long long>(1000.0 * settings_.fixed_pattern.save_period_s));
  save();
}

void PixelCorrectionKeeper::save() {
  if (!settings_.fixed_pattern.learn) return;
  const std::optional<image::FixedPatternMap> map = session_.fixed_pattern_map();
  if (!map || map->frames_fed() == 0) return;
  try {
    write_fixed_pattern_file(settings_.fixed_pattern.file, *map);
    spdlog::debug("fixed-pattern map {} written: {} frames fed, {} pixels flagged",
                  settings_.fixed_pattern.file.string(), map->frames_fed(), map->flagged_count());
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
}

}  // namespace startrack::daemon
