#include "core/solve/solve_session.hpp"

#include <utility>

#include <Eigen/Geometry>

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
                                  const FrameConditions& conditions) {
  SessionResult out;
  out.model = model();
  const std::optional<TrackingPrior> prior = prior_for(utc_posix_ns, &out.propagated);
  out.solution = solver_.solve(pixels, bit_depth, out.model.model.get(), conditions,
                               prior ? &*prior : nullptr);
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

}  // namespace startrack::solve
