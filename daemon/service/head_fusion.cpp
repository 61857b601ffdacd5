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

// The fused attitude as a frame: the conditions of `newest` (the frame at the fusion time),
// the fusion's solution; `frames`: each head's frame its contribution was aligned from.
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
  history_.resize(ids_.size());
}

namespace {

// The frame of `kept` nearest `utc_ns` (nullptr: none).
const ProcessedFrame* nearest_frame(const std::deque<HeadFusion::Kept>& kept, std::int64_t utc_ns) {
  const ProcessedFrame* best = nullptr;
  std::int64_t best_d = 0;
  for (const HeadFusion::Kept& k : kept) {
    const std::int64_t d = std::abs(k.frame.info.utc_mid_exposure_ns - utc_ns);
    if (!best || d < best_d) {
      best = &k.frame;
      best_d = d;
    }
  }
  return best;
}

bool available(const attitude::HeadObservation& o, int min_stars) {
  return o.unavailable.empty() && static_cast<int>(o.stars.size()) >= min_stars;
}

// A head's frame period: the median spacing of its kept frames (nullopt under two).
std::optional<std::int64_t> frame_period_ns(const std::deque<HeadFusion::Kept>& kept) {
  std::vector<std::int64_t> d;
  for (std::size_t i = 1; i < kept.size(); ++i) {
    const std::int64_t s =
        kept[i].observation.utc_mid_exposure_ns - kept[i - 1].observation.utc_mid_exposure_ns;
    if (s > 0) d.push_back(s);
  }
  if (d.empty()) return std::nullopt;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

HeadFusion::Result HeadFusion::make_result(const attitude::FusedAttitude& fused,
                                           Alignment alignment, const ProcessedFrame& trigger) {
  Result r;
  r.fused = fused;
  r.alignment = alignment;
  r.sequence = ++sequence_;
  // Each head's frame as aligned: its contribution's frame (fusion time - dt_s), the nearest
  // kept one; the frame at the fusion time gives the sample's conditions.
  std::vector<std::optional<ProcessedFrame>> frames(ids_.size());
  const ProcessedFrame* at_fusion = nullptr;
  std::int64_t at_fusion_d = 0;
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    const double dt_s = i < fused.heads.size() ? fused.heads[i].dt_s : 0.0;
    const std::int64_t t = fused.utc_ns - static_cast<std::int64_t>(std::llround(dt_s * 1e9));
    if (const ProcessedFrame* f = nearest_frame(history_[i], t)) {
      frames[i] = *f;
      const std::int64_t d = std::abs(f->info.utc_mid_exposure_ns - fused.utc_ns);
      if (!at_fusion || d < at_fusion_d) {
        at_fusion = f;
        at_fusion_d = d;
      }
    }
  }
  r.frame = fused_frame(fused, r.sequence, at_fusion ? *at_fusion : trigger, frames);
  if (fused.valid) ++valid_;
  std::string status;
  for (const attitude::HeadContribution& c : fused.heads)
    status += (status.empty() ? "" : ", ") + c.head + " " + attitude::to_string(c.outcome);
  status_ = status;
  return r;
}

std::vector<HeadFusion::Result> HeadFusion::on_frame(std::size_t head,
                                                     const ProcessedFrame& frame) {
  std::lock_guard lock(mutex_);
  // The head's solver already turned its stars into the base frame by the head's mounting
  // (SolverOptions::base_from_head): its installation here is the identity.
  std::deque<Kept>& kept = history_.at(head);
  Kept k{solve::head_observation_of(frame.solution, ids_[head], Eigen::Matrix3d::Identity(),
                                    frame.info.utc_mid_exposure_ns),
         frame};
  // By time (a head's frames arrive in its sequence order; a repeated time replaces).
  auto at = std::find_if(kept.begin(), kept.end(), [&](const Kept& e) {
    return e.observation.utc_mid_exposure_ns >= k.observation.utc_mid_exposure_ns;
  });
  if (at != kept.end() && at->observation.utc_mid_exposure_ns == k.observation.utc_mid_exposure_ns)
    *at = std::move(k);
  else
    kept.insert(at, std::move(k));
  while (kept.size() > kHistoryFrames) kept.pop_front();

  // The newest frame of every head (a head without frames: unavailable).
  std::vector<attitude::HeadObservation> newest;
  newest.reserve(ids_.size());
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    if (!history_[i].empty()) {
      newest.push_back(history_[i].back().observation);
    } else {
      attitude::HeadObservation none;
      none.head = ids_[i];
      none.unavailable = "no frame yet";
      newest.push_back(std::move(none));
    }
  }
  const std::int64_t t_newest =
      attitude::newest_frame_utc_ns(newest).value_or(frame.info.utc_mid_exposure_ns);
  const ProcessedFrame* newest_frame = &frame;
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    if (!history_[i].empty() && newest[i].unavailable.empty() &&
        newest[i].utc_mid_exposure_ns == t_newest)
      newest_frame = &history_[i].back().frame;
  }
  std::vector<Result> out;
  // The INS's rate when the newest frame has a base reference: the heads' newest frames at the
  // newest time, no latency.
  if (newest_frame->conditions && newest_frame->conditions->base_reference &&
      solve::has_attitude(newest_frame->solution)) {
    const frames::AngularVelocity rate = base_reference_rate(
        *newest_frame->conditions->base_reference, newest_frame->conditions->site,
        newest_frame->solution.base_from_icrs, base_rate_sigma_rad_s_);
    const attitude::FusedAttitude f = attitude::fuse_heads(newest, t_newest, rate, options_);
    out.push_back(make_result(f, Alignment::kBaseReference, *newest_frame));
    last_fused_utc_ns_ = std::max(last_fused_utc_ns_.value_or(t_newest), t_newest);
    last_heads_used_ = f.heads_used;
    return out;
  }

  // Interpolation. The heads that may hold the fusion time back: the newest frame available
  // and not late (kLateFramePeriods of its own period behind the newest frame of all); a
  // head with one frame only is not late yet. A lost or blinded head drops out of the choice
  // (it still contributes at any time its own frames bracket).
  std::vector<attitude::HeadHistory> all(ids_.size()), pacing(ids_.size());
  std::vector<bool> late(ids_.size(), false);
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    for (const Kept& e : history_[i]) all[i].frames.push_back(e.observation);
    if (history_[i].empty() || !available(history_[i].back().observation, options_.min_stars)) {
      late[i] = true;
      continue;
    }
    if (const auto period = frame_period_ns(history_[i])) {
      const std::int64_t behind = t_newest - history_[i].back().observation.utc_mid_exposure_ns;
      late[i] = static_cast<double>(behind) > kLateFramePeriods * static_cast<double>(*period);
    }
    if (!late[i]) pacing[i] = all[i];
  }
  std::optional<std::int64_t> t_fusion = attitude::interpolation_fusion_utc_ns(pacing, options_);
  if (!t_fusion) {
    // A head that has just (re)joined with too few frames to bracket any time yet does not
    // stop the others: the choice without the heads short of interpolation_frames.
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      int usable = 0;
      for (const attitude::HeadObservation& o : pacing[i].frames)
        usable += available(o, options_.min_stars) &&
                  std::abs(o.utc_mid_exposure_ns - t_newest) <=
                      static_cast<std::int64_t>(std::llround(options_.max_age_s * 1e9));
      if (usable < options_.interpolation_frames) pacing[i].frames.clear();
    }
    t_fusion = attitude::interpolation_fusion_utc_ns(pacing, options_);
  }
  if (!t_fusion) return out;
  // Every frame time after the last fused one up to t_fusion, in order (a frame's time is
  // fused once the heads bracket it).
  std::vector<std::int64_t> times;
  for (const attitude::HeadHistory& h : all) {
    for (const attitude::HeadObservation& o : h.frames) {
      const std::int64_t t = o.utc_mid_exposure_ns;
      if (available(o, options_.min_stars) && t <= *t_fusion &&
          (!last_fused_utc_ns_ || t > *last_fused_utc_ns_))
        times.push_back(t);
    }
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  if (times.empty() && last_fused_utc_ns_ && *t_fusion == *last_fused_utc_ns_) {
    // The same time again: published only when this frame adds a head to it.
    const attitude::FusedAttitude f =
        attitude::fuse_head_histories(all, *t_fusion, std::nullopt, options_);
    if (f.heads_used > last_heads_used_) {
      out.push_back(make_result(f, Alignment::kInterpolation, frame));
      last_heads_used_ = f.heads_used;
    }
    return out;
  }
  for (const std::int64_t t : times) {
    const attitude::FusedAttitude f = attitude::fuse_head_histories(all, t, std::nullopt, options_);
    out.push_back(make_result(f, Alignment::kInterpolation, frame));
    last_fused_utc_ns_ = t;
    last_heads_used_ = f.heads_used;
  }
  return out;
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
  // From the fusion time: the trigger's own latency plus how long after it the trigger was
  // taken (the interpolation's wait for the frame after the fusion time).
  const double behind_s =
      f.valid ? 1e-9 * static_cast<double>(trigger.info.utc_mid_exposure_ns - f.utc_ns) : 0.0;
  a.latency_ns =
      static_cast<std::int64_t>(std::llround((trigger.latency_s + std::max(0.0, behind_s)) * 1e9));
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
