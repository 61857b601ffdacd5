#include "daemon/service/head_fusion.hpp"

#include <algorithm>
#include <cmath>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "core/attitude/frames.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/solve/head_observation.hpp"
#include "daemon/service/messages.hpp"

namespace startrack::daemon {

namespace {

// The body rate from the track: the two last fused attitudes at least a spacing apart
// (mean_rate_between's linear case, a constant rate). Its error enters every fused
// covariance, dt_h times, and the track is made of fused attitudes: with dt_h up to
// max_age_s, the rate error sqrt(2) sigma / spacing times dt_h must stay well below sigma,
// else the fused covariance feeds on itself (three points 20 ms apart did: 500" of roll in
// the GigE test). spacing = max(1 s, 3 max_age_s) keeps that term below 0.5 sigma. The price:
// the mean rate over the spacing, which lags a rolling ship (docs/operations.md).
constexpr std::size_t kTrackLength = 2;
std::int64_t track_spacing_ns(double max_age_s) {
  return static_cast<std::int64_t>(std::llround(std::max(1.0, 3.0 * max_age_s) * 1e9));
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ",") + n;
  return s;
}

}  // namespace

HeadFusion::HeadFusion(const Settings& settings) {
  for (const HeadSettings& h : settings.heads) ids_.push_back(h.id);
  options_.max_age_s = settings.fusion.max_age_s;
  options_.min_stars = settings.fusion.min_stars;
  options_.validate();
  latest_.resize(ids_.size());
}

HeadFusion::Result HeadFusion::on_frame(std::size_t head, const ProcessedFrame& frame) {
  std::lock_guard lock(mutex_);
  // The head's solver already turned its stars into the base frame by the head's mounting
  // (SolverOptions::base_from_head): its installation here is the identity.
  latest_.at(head) = solve::head_observation_of(
      frame.solution, ids_[head], Eigen::Matrix3d::Identity(), frame.info.utc_mid_exposure_ns);
  std::vector<attitude::HeadObservation> heads;
  heads.reserve(ids_.size());
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    if (latest_[i]) {
      heads.push_back(*latest_[i]);
    } else {
      attitude::HeadObservation none;
      none.head = ids_[i];
      none.unavailable = "no frame yet";
      heads.push_back(std::move(none));
    }
  }
  // The fusion time: the newest frame of any head (a late frame does not move it back).
  const std::int64_t t_fusion =
      attitude::newest_frame_utc_ns(heads).value_or(frame.info.utc_mid_exposure_ns);
  // The body rate from the fused track, over the span the heads' frames are brought across.
  // A track whose newest attitude is three spacings old is no longer the ship's motion.
  const std::int64_t spacing_ns = track_spacing_ns(options_.max_age_s);
  if (!track_.empty() && t_fusion - track_.back().utc_ns > 3 * spacing_ns) track_.clear();
  std::optional<frames::AngularVelocity> rate;
  std::int64_t t_oldest = t_fusion;
  for (const attitude::HeadObservation& h : heads) {
    if (h.unavailable.empty()) t_oldest = std::min(t_oldest, h.utc_mid_exposure_ns);
  }
  if (track_.size() >= 2 && t_oldest < t_fusion) {
    rate = attitude::mean_rate_between(
        std::vector<attitude::TimedAttitude>(track_.begin(), track_.end()), t_oldest, t_fusion);
  }
  Result r;
  r.fused = attitude::fuse_heads(heads, t_fusion, rate, options_);
  r.sequence = ++sequence_;
  if (r.fused.valid) {
    ++valid_;
    if (track_.empty() || r.fused.utc_ns - track_.back().utc_ns >= spacing_ns) {
      track_.push_back({r.fused.utc_ns, r.fused.base_from_icrs, r.fused.covariance_rad2});
      if (track_.size() > kTrackLength) track_.pop_front();
    }
  }
  std::string status;
  for (const attitude::HeadContribution& c : r.fused.heads)
    status += (status.empty() ? "" : ", ") + c.head + " " + attitude::to_string(c.outcome);
  status_ = status;
  return r;
}

std::string HeadFusion::heads_status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

std::uint64_t HeadFusion::fused_valid() const {
  std::lock_guard lock(mutex_);
  return valid_;
}

dds::Attitude fused_attitude_message(const HeadFusion::Result& result,
                                     const ProcessedFrame& trigger, const std::string& sensor_id,
                                     std::size_t heads_configured) {
  const attitude::FusedAttitude& f = result.fused;
  dds::Attitude a = attitude_message(trigger, sensor_id);
  a.sequence = result.sequence;
  a.frame_time = dds::timestamp_from_utc_posix_ns(f.utc_ns);
  a.heads_configured = static_cast<std::uint32_t>(heads_configured);
  dds::copy_bounded(a.heads_used, joined(f.contributing()));
  // The local level of the fused attitude is not computed yet (docs/operations.md).
  a.local_level_valid = false;
  a.yaw_rad = a.pitch_rad = a.roll_rad = 0.0;
  a.sigma_yaw_rad = a.sigma_pitch_rad = a.sigma_roll_level_rad = 0.0;
  for (int i = 0; i < 4; ++i) a.q_base_from_ned[i] = i == 0 ? 1.0 : 0.0;
  for (double& v : a.level_covariance_rad2) v = 0.0;
  a.star_minus_base_valid = false;  // needs the local level
  for (int i = 0; i < 3; ++i) a.star_minus_base_rad[i] = a.star_minus_base_sigma_rad[i] = 0.0;
  std::string reason;
  for (const attitude::HeadContribution& c : f.heads) {
    if (c.outcome == attitude::HeadOutcome::kUsed) continue;
    reason += (reason.empty() ? "" : "; ") + c.head + ": " + attitude::to_string(c.outcome);
  }
  if (!f.valid) {
    a.status = startrack_ATTITUDE_NOT_IDENTIFIED;
    for (double& v : a.covariance_rad2) v = 0.0;
    for (int i = 0; i < 4; ++i) a.q_base_from_icrs[i] = i == 0 ? 1.0 : 0.0;
    a.boresight_ra_rad = a.boresight_dec_rad = a.boresight_roll_rad = 0.0;
    a.sigma_cross_boresight_rad = a.sigma_roll_rad = 0.0;
    a.stars_matched = 0;
    a.residual_rms_rad = 0.0;
    dds::copy_bounded(a.reason, "no head contributed: " + reason);
    return a;
  }
  a.status = startrack_ATTITUDE_VALID;
  const auto q = frames::scalar_first(frames::attitude_quaternion(f.base_from_icrs));
  for (int i = 0; i < 4; ++i) a.q_base_from_icrs[i] = q[static_cast<std::size_t>(i)];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a.covariance_rad2[3 * r + c] = f.covariance_rad2(r, c);
  }
  const frames::SkyPointing p = frames::sky_pointing_of(f.base_from_icrs);
  a.boresight_ra_rad = p.ra_rad;
  a.boresight_dec_rad = p.dec_rad;
  a.boresight_roll_rad = p.roll_rad;
  // As FrameSolver: boresight along base -z.
  a.sigma_cross_boresight_rad =
      std::sqrt(0.5 * (f.covariance_rad2(0, 0) + f.covariance_rad2(1, 1)));
  a.sigma_roll_rad = std::sqrt(f.covariance_rad2(2, 2));
  a.stars_matched = static_cast<std::uint32_t>(f.stars);
  a.residual_rms_rad = arcsec_to_rad(f.residual_rms_arcsec);
  dds::copy_bounded(a.reason, reason.empty() ? std::string() : "heads missing: " + reason);
  return a;
}

}  // namespace startrack::daemon
