#include "daemon/service/head_fusion.hpp"

#include <algorithm>
#include <cmath>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/timestamp.hpp"
#include "core/attitude/base_comparison.hpp"
#include "core/attitude/frames.hpp"
#include "core/attitude/wahba.hpp"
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

constexpr double kEarthRotation_rad_s = 7.292115e-5;  // IERS conventions (2010), omega

// The local level of the fused attitude: base_from_ned = base_from_icrs ned_from_icrs(t)^T at
// the fusion time (a pure rotation), then the part of refraction and diurnal aberration the
// heads' own local levels measured (each head's observed-place solution against its pure
// rotation, frame_solver's local_level_of) as the fusion joins them: the small rotations e_h
// weighted by each head's information, e = (sum W_h)^-1 sum W_h e_h, W_h = C_h^-1 of its
// contribution (to first order what one Wahba of all stars against observed places gives).
// nullopt without time or site (as a single head) or references of another kind.
std::optional<frames::LocalLevelAttitude> fused_local_level(
    const attitude::FusedAttitude& f, const ProcessedFrame& newest,
    const std::vector<std::optional<ProcessedFrame>>& frames) {
  if (!f.valid || !f.apparent_references || !newest.conditions || !newest.conditions->time ||
      !newest.conditions->site)
    return std::nullopt;
  const solve::FrameConditions& c = *newest.conditions;
  const Eigen::Matrix3d pure =
      f.base_from_icrs * frames::ned_from_icrs(*c.time, *c.site, c.eop).transpose();
  Eigen::Matrix3d weight_sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < f.heads.size() && i < frames.size(); ++i) {
    const attitude::HeadContribution& h = f.heads[i];
    if (h.outcome != attitude::HeadOutcome::kUsed || !frames[i]) continue;
    const ProcessedFrame& own = *frames[i];
    const solve::FrameSolution& s = own.solution;
    if (!s.base_angles || !own.conditions || !own.conditions->time || !own.conditions->site)
      continue;
    const solve::FrameConditions& oc = *own.conditions;
    const Eigen::Matrix3d own_pure =
        s.base_from_icrs * frames::ned_from_icrs(*oc.time, *oc.site, oc.eop).transpose();
    const Eigen::Vector3d e = attitude::attitude_error_rad(s.local_level.base_from_ned, own_pure);
    const Eigen::Matrix3d w = h.covariance_rad2.inverse();
    if (!w.allFinite()) continue;
    weight_sum += w;
    weighted += w * e;
  }
  frames::LocalLevelAttitude level;
  level.base_from_ned = pure;
  if (weight_sum.determinant() > 0.0) {
    const Eigen::Vector3d e = weight_sum.ldlt().solve(weighted);
    level.base_from_ned = attitude::base_motion(e, 1.0) * pure;  // exp(-[e x]) pure
  }
  level.covariance_rad2 = f.covariance_rad2;
  return level;
}

// The fused attitude as a frame: the newest frame's sequence, time and conditions, the
// fusion's solution.
ProcessedFrame fused_frame(const attitude::FusedAttitude& f, std::uint64_t sequence,
                           const ProcessedFrame& newest,
                           const std::vector<std::optional<ProcessedFrame>>& frames) {
  ProcessedFrame out;
  out.sequence = sequence;
  out.info = newest.info;
  out.info.utc_mid_exposure_ns = f.valid ? f.utc_ns : newest.info.utc_mid_exposure_ns;
  out.conditions = newest.conditions;
  out.calibration_id = newest.calibration_id;
  out.model_name = newest.model_name;
  out.latency_s = newest.latency_s;
  solve::FrameSolution& s = out.solution;
  s.mode = newest.solution.mode;
  s.calibrated = newest.solution.calibrated;
  s.true_attitude = f.apparent_references;
  s.false_match_probability = 0.0;
  for (std::size_t i = 0; i < f.heads.size() && i < frames.size(); ++i) {
    if (!frames[i]) continue;
    s.stars_extracted += frames[i]->solution.stars_extracted;
    if (f.heads[i].outcome != attitude::HeadOutcome::kUsed) continue;
    const solve::FrameSolution& h = frames[i]->solution;
    s.matched.insert(s.matched.end(), h.matched.begin(), h.matched.end());
    s.false_match_probability = std::max(s.false_match_probability, h.false_match_probability);
    s.refraction_applied = s.refraction_applied || h.refraction_applied;
  }
  if (!f.valid) {
    s.status = solve::SolveStatus::kNotIdentified;
    s.matched.clear();
    s.false_match_probability = 1.0;
    return out;
  }
  s.status = solve::SolveStatus::kValid;
  s.base_from_icrs = f.base_from_icrs;
  s.covariance_rad2 = f.covariance_rad2;
  s.pointing = frames::sky_pointing_of(f.base_from_icrs);
  // As FrameSolver: boresight along base -z.
  s.sigma_cross_boresight_rad =
      std::sqrt(0.5 * (f.covariance_rad2(0, 0) + f.covariance_rad2(1, 1)));
  s.sigma_roll_rad = std::sqrt(f.covariance_rad2(2, 2));
  s.residual_rms_arcsec = f.residual_rms_arcsec;
  if (const auto level = fused_local_level(f, newest, frames)) {
    s.local_level = *level;
    s.base_angles = frames::base_angles_of(level->base_from_ned.transpose());
    const Eigen::Matrix3d c =
        attitude::base_angles_covariance_rad2(level->base_from_ned, level->covariance_rad2);
    s.base_angles_sigma_rad =
        Eigen::Vector3d(std::sqrt(std::max(0.0, c(0, 0))), std::sqrt(std::max(0.0, c(1, 1))),
                        std::sqrt(std::max(0.0, c(2, 2))));
  } else {
    s.refraction_applied = false;
  }
  return out;
}

}  // namespace

HeadFusion::HeadFusion(const Settings& settings) {
  for (const HeadSettings& h : settings.heads) ids_.push_back(h.id);
  options_.max_age_s = settings.fusion.max_age_s;
  options_.min_stars = settings.fusion.min_stars;
  options_.validate();
  base_rate_sigma_rad_s_ = settings.fusion.base_rate_sigma_rad_s;
  latest_.resize(ids_.size());
  frames_.resize(ids_.size());
}

HeadFusion::Result HeadFusion::on_frame(std::size_t head, const ProcessedFrame& frame) {
  std::lock_guard lock(mutex_);
  // The head's solver already turned its stars into the base frame by the head's mounting
  // (SolverOptions::base_from_head): its installation here is the identity.
  latest_.at(head) = solve::head_observation_of(
      frame.solution, ids_[head], Eigen::Matrix3d::Identity(), frame.info.utc_mid_exposure_ns);
  frames_.at(head) = frame;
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
  // The newest frame: the one at the fusion time (its conditions are the fused sample's).
  std::size_t newest = head;
  for (std::size_t i = 0; i < heads.size(); ++i) {
    const attitude::HeadObservation& h = heads[i];
    if (!h.unavailable.empty()) continue;
    t_oldest = std::min(t_oldest, h.utc_mid_exposure_ns);
    if (h.utc_mid_exposure_ns == t_fusion && frames_[i]) newest = i;
  }
  const ProcessedFrame& newest_frame = *frames_[newest];
  Result r;
  // The INS's rate when the newest frame has a base reference (it needs no track), else the
  // fused track's.
  if (newest_frame.conditions && newest_frame.conditions->base_reference &&
      solve::has_attitude(newest_frame.solution)) {
    rate =
        base_reference_rate(*newest_frame.conditions->base_reference, newest_frame.conditions->site,
                            newest_frame.solution.base_from_icrs, base_rate_sigma_rad_s_);
    r.rate_source = RateSource::kBaseReference;
  } else if (track_.size() >= 2 && t_oldest < t_fusion) {
    rate = attitude::mean_rate_between(
        std::vector<attitude::TimedAttitude>(track_.begin(), track_.end()), t_oldest, t_fusion);
    r.rate_source = RateSource::kTrack;
  }
  r.fused = attitude::fuse_heads(heads, t_fusion, rate, options_);
  r.sequence = ++sequence_;
  r.frame = fused_frame(r.fused, r.sequence, newest_frame, frames_);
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
  dds::Attitude a = attitude_message(result.frame, sensor_id);
  a.latency_ns = static_cast<std::int64_t>(std::llround(trigger.latency_s * 1e9));
  a.heads_configured = static_cast<std::uint32_t>(heads_configured);
  dds::copy_bounded(a.heads_used, joined(f.contributing()));
  std::string reason;
  for (const attitude::HeadContribution& c : f.heads) {
    if (c.outcome == attitude::HeadOutcome::kUsed) continue;
    reason += (reason.empty() ? "" : "; ") + c.head + ": " + attitude::to_string(c.outcome);
  }
  if (!f.valid) {
    dds::copy_bounded(a.reason, "no head contributed: " + reason);
    return a;
  }
  // attitude_message's reason (e.g. no local level: why), after the heads that are missing.
  std::string own = dds::to_string(a.reason);
  if (!reason.empty()) own = "heads missing: " + reason + (own.empty() ? "" : "; " + own);
  dds::copy_bounded(a.reason, own);
  return a;
}

frames::AngularVelocity base_reference_rate(const attitude::BaseReference& base,
                                            const std::optional<astro::Site>& site,
                                            const Eigen::Matrix3d& base_from_icrs,
                                            double sigma_rad_s) {
  Eigen::Vector3d earth_base;
  if (site) {
    const Eigen::Vector3d earth_ned(kEarthRotation_rad_s * std::cos(site->latitude_rad), 0.0,
                                    -kEarthRotation_rad_s * std::sin(site->latitude_rad));
    earth_base = base.ned_from_base.transpose() * earth_ned;
  } else {
    earth_base = base_from_icrs * Eigen::Vector3d(0.0, 0.0, kEarthRotation_rad_s);
  }
  frames::AngularVelocity w;
  w.base_rad_s = base.rate_base_rad_s + earth_base;
  w.covariance_rad2_s2 = Eigen::Matrix3d::Identity() * sigma_rad_s * sigma_rad_s;
  return w;
}

}  // namespace startrack::daemon
