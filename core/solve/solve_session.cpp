#include "core/solve/solve_session.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Geometry>

#include "core/common/input_error.hpp"
#include "core/ident/identifier.hpp"

namespace startrack::solve {

SolveSession::SolveSession(const ident::PatternDatabase& db, SolverOptions options,
                           ModelInUse initial)
    : solver_(db, std::move(options)), model_(std::move(initial)) {}

void SolveSession::set_model(ModelInUse model) {
  std::lock_guard lock(model_mutex_);
  model_ = std::move(model);
}

ModelInUse SolveSession::model() const {
  std::lock_guard lock(model_mutex_);
  return model_;
}

std::optional<TrackingPrior> SolveSession::prior_for(std::optional<std::int64_t> utc_posix_ns,
                                                     bool* propagated) const {
  if (propagated != nullptr) *propagated = false;
  std::lock_guard lock(prior_mutex_);
  if (!latest_) return std::nullopt;
  TrackingPrior prior = latest_->prior;
  // With two consecutive earlier solutions, the prior is propagated to this frame's time at
  // their body rate (a rolling ship moves tens of pixels between frames).
  if (before_ && utc_posix_ns && latest_->utc_posix_ns && before_->utc_posix_ns &&
      *latest_->utc_posix_ns > *before_->utc_posix_ns && *utc_posix_ns > *latest_->utc_posix_ns) {
    const double dt_s = 1e-9 * static_cast<double>(*latest_->utc_posix_ns - *before_->utc_posix_ns);
    const double ahead_s = 1e-9 * static_cast<double>(*utc_posix_ns - *latest_->utc_posix_ns);
    if (dt_s < kMaxRateAge_s && ahead_s < kMaxRateAge_s) {
      const Eigen::Matrix3d& r1 = before_->prior.sensor_from_icrs;
      const Eigen::Matrix3d& r2 = latest_->prior.sensor_from_icrs;
      // r2 = exp(-[w dt x]) r1 (core/ident/identifier.hpp): the angle-axis of r2 r1^T is -w dt.
      const Eigen::AngleAxisd delta(Eigen::Matrix3d(r2 * r1.transpose()));
      const Eigen::Vector3d rate_rad_s = -delta.angle() * delta.axis() / dt_s;
      prior.sensor_from_icrs = ident::propagate_attitude(r2, rate_rad_s, ahead_s);
      if (propagated != nullptr) *propagated = true;
    }
  }
  return prior;
}

void SolveSession::record(std::uint64_t sequence, std::optional<std::int64_t> utc_posix_ns,
                          const FrameSolution& solution) {
  if (!has_attitude(solution)) return;
  const std::optional<TrackingPrior> prior = tracking_prior_of(solution);
  if (!prior) return;
  std::lock_guard lock(prior_mutex_);
  if (latest_ && sequence <= latest_->sequence) return;  // a newer frame already finished
  const bool consecutive = latest_ && sequence == latest_->sequence + 1;
  before_ = consecutive ? latest_ : std::nullopt;
  latest_ = Prior{*prior, sequence, utc_posix_ns};
}

SessionResult SolveSession::solve(const image::ImageView& pixels, int bit_depth,
                                  std::uint64_t sequence, std::optional<std::int64_t> utc_posix_ns,
                                  const FrameConditions& conditions,
                                  const image::TileRunner& tiles) {
  SessionResult out;
  out.model = model();
  const std::optional<TrackingPrior> prior = prior_for(utc_posix_ns, &out.propagated);
  image::Image corrected;
  const image::ImageView view = corrected_view(pixels, bit_depth, corrected);
  out.solution = solver_.solve(view, bit_depth, out.model.model.get(), conditions,
                               prior ? &*prior : nullptr, tiles);
  record(sequence, utc_posix_ns, out.solution);
  return out;
}

SessionResult SolveSession::solve_centroids(const std::vector<Centroid>& centroids, int width_px,
                                            int height_px, std::uint64_t sequence,
                                            std::optional<std::int64_t> utc_posix_ns,
                                            const FrameConditions& conditions) {
  SessionResult out;
  out.model = model();
  const std::optional<TrackingPrior> prior = prior_for(utc_posix_ns, &out.propagated);
  out.solution = solver_.solve_centroids(centroids, width_px, height_px, out.model.model.get(),
                                         conditions, prior ? &*prior : nullptr);
  record(sequence, utc_posix_ns, out.solution);
  return out;
}

void SolveSession::set_dark_flat(std::shared_ptr<const image::DarkFlat> dark_flat) {
  std::lock_guard lock(correction_mutex_);
  dark_flat_ = std::move(dark_flat);
}

void SolveSession::enable_fixed_pattern(FixedPatternLearning learning,
                                        std::optional<image::FixedPatternMap> initial) {
  image::validate(learning.map);
  if (learning.learn_every_frames < 1) {
    throw_bad_value("fixed-pattern learn_every_frames", learning.learn_every_frames, "options",
                    "must be >= 1");
  }
  if (!(learning.min_motion_px >= 0.0)) {
    throw_bad_value("fixed-pattern min_motion_px", learning.min_motion_px, "options",
                    "must be >= 0");
  }
  Pattern p;
  p.since_fed = learning.learn_every_frames;  // the first frame is fed
  p.learning = learning;
  if (initial) {
    p.map =
        image::FixedPatternMap::from_scores(initial->width_px(), initial->height_px(),
                                            initial->frames_fed(), initial->scores(), learning.map);
    p.mask = std::make_shared<const image::PixelMask>(p.map->mask());
  }
  std::lock_guard lock(pattern_mutex_);
  pattern_ = std::move(p);
}

std::optional<image::FixedPatternMap> SolveSession::fixed_pattern_map() const {
  std::lock_guard lock(pattern_mutex_);
  if (!pattern_) return std::nullopt;
  return pattern_->map;
}

int SolveSession::fixed_pattern_flagged() const {
  std::lock_guard lock(pattern_mutex_);
  return pattern_ && pattern_->mask ? static_cast<int>(pattern_->mask->pixels.size()) : 0;
}

void SolveSession::learn_fixed_pattern(const image::ImageView& pixels, int bit_depth) {
  std::shared_ptr<const image::DarkFlat> dark_flat;
  {
    std::lock_guard lock(correction_mutex_);
    dark_flat = dark_flat_;
  }
  image::Image corrected;
  if (dark_flat && !dark_flat->empty()) {
    corrected = image::apply_dark_flat(pixels, bit_depth, *dark_flat);
  }
  (void)learn_and_mask(corrected.empty() ? pixels : image::view_of(corrected), true);
}

std::shared_ptr<const image::PixelMask> SolveSession::learn_and_mask(const image::ImageView& base,
                                                                     bool force) {
  std::lock_guard lock(pattern_mutex_);
  if (!pattern_) return nullptr;
  Pattern& p = *pattern_;
  if (!p.map || p.map->width_px() != base.width_px || p.map->height_px() != base.height_px) {
    p.map = image::FixedPatternMap(base.width_px, base.height_px, p.learning.map);
    p.mask = nullptr;
    p.fed_prior_sequence.reset();
  }
  const bool due = force || (p.learning.learn && ++p.since_fed >= p.learning.learn_every_frames);
  if (!due) return p.mask;
  // The motion since the map was last fed, from the latest solution (unknown = feed).
  bool moved = true;
  std::optional<std::uint64_t> latest_sequence;
  Eigen::Vector3d boresight = Eigen::Vector3d::UnitZ();
  {
    std::lock_guard prior_lock(prior_mutex_);
    if (latest_) {
      latest_sequence = latest_->sequence;
      boresight = latest_->prior.sensor_from_icrs.row(2).transpose();
      if (p.fed_prior_sequence && *p.fed_prior_sequence != latest_->sequence) {
        const double angle_rad = std::acos(std::clamp(boresight.dot(p.fed_boresight), -1.0, 1.0));
        moved = angle_rad * latest_->prior.camera.focal_px >= p.learning.min_motion_px;
      }
    }
  }
  if (!force && !moved) return p.mask;
  p.map->update(base);
  p.since_fed = 0;
  p.fed_prior_sequence = latest_sequence;
  p.fed_boresight = boresight;
  p.mask = std::make_shared<const image::PixelMask>(p.map->mask());
  return p.mask;
}

image::ImageView SolveSession::corrected_view(const image::ImageView& pixels, int bit_depth,
                                              image::Image& corrected) {
  std::shared_ptr<const image::DarkFlat> dark_flat;
  {
    std::lock_guard lock(correction_mutex_);
    dark_flat = dark_flat_;
  }
  if (dark_flat && !dark_flat->empty()) {
    corrected = image::apply_dark_flat(pixels, bit_depth, *dark_flat);
  }
  const image::ImageView base = corrected.empty() ? pixels : image::view_of(corrected);
  const std::shared_ptr<const image::PixelMask> mask = learn_and_mask(base, false);
  if (mask && !mask->empty() && mask->width_px == pixels.width_px &&
      mask->height_px == pixels.height_px) {
    if (corrected.empty()) corrected = image::copy_of(pixels);
    image::apply_mask(corrected, *mask);
  }
  return corrected.empty() ? pixels : image::view_of(corrected);
}

}  // namespace startrack::solve
