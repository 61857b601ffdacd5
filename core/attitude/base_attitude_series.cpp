#include "core/attitude/base_attitude_series.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

#include "core/attitude/frames.hpp"
#include "core/common/input_error.hpp"

namespace startrack::attitude {
namespace {

constexpr double kNsPerS = 1e9;

double seconds_between(std::int64_t a_ns, std::int64_t b_ns) {
  return static_cast<double>(b_ns - a_ns) / kNsPerS;
}

bool finite(const BaseAttitudeSample& s) {
  return std::isfinite(s.q_ned_from_base.w()) && s.q_ned_from_base.vec().allFinite() &&
         s.sigma_rad.allFinite();
}

void check_limit(double value, const char* name) {
  if (!(std::isfinite(value) && value > 0.0))
    throw_bad_value(name, value, "BaseAttitudeLimits", "must be positive and finite");
}

std::string describe(const std::string& source, std::int64_t utc_ns) {
  std::ostringstream s;
  s << "base attitude sample of '" << source << "' at " << utc_ns << " ns";
  return s.str();
}

SampleResult refuse(SampleRefusal refusal, std::string reason) {
  return SampleResult{refusal, std::move(reason)};
}

LookupResult missing(LookupRefusal refusal, std::string reason) {
  LookupResult r;
  r.refusal = refusal;
  r.reason = std::move(reason);
  return r;
}

}  // namespace

const char* to_string(SampleRefusal refusal) {
  switch (refusal) {
    case SampleRefusal::kNone:
      return "none";
    case SampleRefusal::kNonFinite:
      return "non_finite";
    case SampleRefusal::kNotRotation:
      return "not_rotation";
    case SampleRefusal::kBadSigma:
      return "bad_sigma";
    case SampleRefusal::kOutOfOrder:
      return "out_of_order";
    case SampleRefusal::kFuture:
      return "future";
  }
  return "unknown";
}

const char* to_string(LookupRefusal refusal) {
  switch (refusal) {
    case LookupRefusal::kNone:
      return "none";
    case LookupRefusal::kNoSamples:
      return "no_samples";
    case LookupRefusal::kStale:
      return "stale";
    case LookupRefusal::kBeyondNewest:
      return "beyond_newest";
    case LookupRefusal::kBeforeOldest:
      return "before_oldest";
    case LookupRefusal::kGap:
      return "gap";
  }
  return "unknown";
}

Eigen::Vector3d rotation_vector_of(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double n = q.vec().norm();
  if (n < 1e-300) return Eigen::Vector3d::Zero();
  // angle = 2 atan2(|v|, w): accurate at every angle; the small-angle limit is 2 v / w.
  return (2.0 * std::atan2(n, q.w()) / n) * q.vec();
}

BaseAttitudeSeries::BaseAttitudeSeries(BaseAttitudeLimits limits) : limits_(limits) {
  check_limit(limits_.max_span_s, "max_span_s");
  check_limit(limits_.max_norm_error, "max_norm_error");
  check_limit(limits_.max_future_s, "max_future_s");
  check_limit(limits_.max_age_s, "max_age_s");
  check_limit(limits_.max_hold_s, "max_hold_s");
  check_limit(limits_.max_gap_s, "max_gap_s");
  if (limits_.max_samples < 2)
    throw_bad_value("max_samples", limits_.max_samples, "BaseAttitudeLimits", "must be >= 2");
}

std::optional<std::int64_t> BaseAttitudeSeries::newest_ns() const {
  if (samples_.empty()) return std::nullopt;
  return samples_.back().utc_ns;
}

SampleResult BaseAttitudeSeries::add(const BaseAttitudeSample& sample, std::int64_t now_ns) {
  const std::string what = describe(sample.source, sample.utc_ns);
  if (!finite(sample))
    return refuse(SampleRefusal::kNonFinite, what + " has a non-finite attitude or sigma");
  const double norm = sample.q_ned_from_base.norm();
  if (!(std::abs(norm - 1.0) <= limits_.max_norm_error)) {
    std::ostringstream s;
    s << what << " has a quaternion of norm " << norm
      << ", not a rotation (allowed |norm - 1| <= " << limits_.max_norm_error << ")";
    return refuse(SampleRefusal::kNotRotation, s.str());
  }
  if (!(sample.sigma_rad.minCoeff() > 0.0)) {
    std::ostringstream s;
    s << what << " has a sigma of " << sample.sigma_rad.minCoeff() << " rad, must be > 0";
    return refuse(SampleRefusal::kBadSigma, s.str());
  }
  if (!samples_.empty() && sample.utc_ns <= samples_.back().utc_ns) {
    std::ostringstream s;
    s << what << " is not after the newest sample (" << samples_.back().utc_ns
      << " ns): late or duplicate";
    return refuse(SampleRefusal::kOutOfOrder, s.str());
  }
  const double ahead_s = seconds_between(now_ns, sample.utc_ns);
  if (ahead_s > limits_.max_future_s) {
    std::ostringstream s;
    s << what << " is " << ahead_s << " s ahead of the receiver's clock (allowed "
      << limits_.max_future_s << " s)";
    return refuse(SampleRefusal::kFuture, s.str());
  }
  BaseAttitudeSample kept = sample;
  kept.q_ned_from_base.normalize();
  if (kept.q_ned_from_base.w() < 0.0) kept.q_ned_from_base.coeffs() *= -1.0;
  samples_.push_back(std::move(kept));
  const auto span_ns = static_cast<std::int64_t>(limits_.max_span_s * kNsPerS);
  while (samples_.size() > limits_.max_samples ||
         (samples_.size() > 2 && samples_.back().utc_ns - samples_.front().utc_ns > span_ns))
    samples_.pop_front();
  return {};
}

LookupResult BaseAttitudeSeries::at(std::int64_t utc_ns) const {
  if (samples_.empty())
    return missing(LookupRefusal::kNoSamples, "no base attitude sample received");
  const BaseAttitudeSample& newest = samples_.back();
  const double after_newest_s = seconds_between(newest.utc_ns, utc_ns);
  if (after_newest_s > limits_.max_age_s) {
    std::ostringstream s;
    s << "base attitude of '" << newest.source << "' is stale: the newest sample is "
      << after_newest_s << " s before the frame (allowed " << limits_.max_age_s << " s)";
    return missing(LookupRefusal::kStale, s.str());
  }
  if (after_newest_s > limits_.max_hold_s) {
    std::ostringstream s;
    s << "frame is " << after_newest_s << " s after the newest base attitude sample of '"
      << newest.source << "' (no extrapolation beyond " << limits_.max_hold_s << " s)";
    return missing(LookupRefusal::kBeyondNewest, s.str());
  }
  if (utc_ns < samples_.front().utc_ns) {
    std::ostringstream s;
    s << "frame is " << seconds_between(utc_ns, samples_.front().utc_ns)
      << " s before the oldest base attitude sample kept of '" << newest.source << "'";
    return missing(LookupRefusal::kBeforeOldest, s.str());
  }

  BaseReference ref;
  ref.source = newest.source;
  if (utc_ns >= newest.utc_ns) {
    // Held (within max_hold_s): the newest sample, its covariance grown by the motion the
    // last rate implies over the hold, per axis.
    Eigen::Vector3d rate = Eigen::Vector3d::Zero();
    if (samples_.size() >= 2) {
      const BaseAttitudeSample& prev = samples_[samples_.size() - 2];
      const double dt_s = seconds_between(prev.utc_ns, newest.utc_ns);
      if (dt_s <= limits_.max_gap_s)
        rate = rotation_vector_of(prev.q_ned_from_base.conjugate() * newest.q_ned_from_base) / dt_s;
    }
    const double moved_rad = rate.norm() * after_newest_s;
    ref.ned_from_base = newest.q_ned_from_base.toRotationMatrix();
    ref.covariance_rad2 = newest.sigma_rad.cwiseAbs2().asDiagonal();
    ref.covariance_rad2.diagonal().array() += moved_rad * moved_rad;
    ref.rate_base_rad_s = rate;
    LookupResult r;
    r.reference = std::move(ref);
    return r;
  }

  // First sample after utc_ns; its predecessor is at or before utc_ns.
  const auto after =
      std::upper_bound(samples_.begin(), samples_.end(), utc_ns,
                       [](std::int64_t t, const BaseAttitudeSample& s) { return t < s.utc_ns; });
  const BaseAttitudeSample& s1 = *after;
  const BaseAttitudeSample& s0 = *(after - 1);
  const double dt_s = seconds_between(s0.utc_ns, s1.utc_ns);
  if (dt_s > limits_.max_gap_s) {
    std::ostringstream s;
    s << "base attitude of '" << s1.source << "' has a gap of " << dt_s
      << " s about the frame (allowed " << limits_.max_gap_s << " s)";
    return missing(LookupRefusal::kGap, s.str());
  }
  const double f = seconds_between(s0.utc_ns, utc_ns) / dt_s;
  const Eigen::Quaterniond q = s0.q_ned_from_base.slerp(f, s1.q_ned_from_base).normalized();
  ref.ned_from_base = q.toRotationMatrix();
  // Each sample's dtheta is in its own base frame; turn it into the interpolated one.
  const Eigen::Matrix3d c0 = frames::covariance_in_frame(
      ref.ned_from_base.transpose() * s0.q_ned_from_base.toRotationMatrix(),
      Eigen::Matrix3d(s0.sigma_rad.cwiseAbs2().asDiagonal()));
  const Eigen::Matrix3d c1 = frames::covariance_in_frame(
      ref.ned_from_base.transpose() * s1.q_ned_from_base.toRotationMatrix(),
      Eigen::Matrix3d(s1.sigma_rad.cwiseAbs2().asDiagonal()));
  ref.covariance_rad2 = (1.0 - f) * c0 + f * c1;
  ref.rate_base_rad_s =
      rotation_vector_of(s0.q_ned_from_base.conjugate() * s1.q_ned_from_base) / dt_s;
  ref.source = s1.source;
  LookupResult r;
  r.reference = std::move(ref);
  return r;
}

LookupResult BaseAttitudeSeries::smoothed_at(std::int64_t utc_ns, double half_window_s) const {
  LookupResult r = at(utc_ns);
  if (!r.reference || !(half_window_s > 0.0)) return r;
  const auto w_ns = static_cast<std::int64_t>(std::llround(half_window_s * kNsPerS));
  const auto first =
      std::lower_bound(samples_.begin(), samples_.end(), utc_ns - w_ns,
                       [](const BaseAttitudeSample& s, std::int64_t t) { return s.utc_ns < t; });
  const auto last =
      std::upper_bound(first, samples_.end(), utc_ns + w_ns,
                       [](std::int64_t t, const BaseAttitudeSample& s) { return t < s.utc_ns; });
  int before = 0, after = 0;
  for (auto it = first; it != last; ++it) {
    if (it->utc_ns <= utc_ns) ++before;
    if (it->utc_ns >= utc_ns) ++after;
  }
  if (before < 2 || after < 2 || before + after < 6) return r;

  // Per axis, the weighted normal equations of (1, tau, tau^2, tau^3).
  const Eigen::Matrix3d centre_t = r.reference->ned_from_base.transpose();
  std::array<Eigen::Matrix4d, 3> normal{};
  std::array<Eigen::Vector4d, 3> rhs{};
  for (int k = 0; k < 3; ++k) {
    normal[static_cast<std::size_t>(k)].setZero();
    rhs[static_cast<std::size_t>(k)].setZero();
  }
  std::vector<std::pair<Eigen::Vector4d, Eigen::Vector3d>> rows;  // (1, tau, tau^2, tau^3), v
  for (auto it = first; it != last; ++it) {
    const double tau = seconds_between(utc_ns, it->utc_ns);
    const Eigen::Vector4d x(1.0, tau, tau * tau, tau * tau * tau);
    const Eigen::Vector3d v =
        rotation_vector_of(Eigen::Quaterniond(centre_t * it->q_ned_from_base.toRotationMatrix()));
    for (int k = 0; k < 3; ++k) {
      const double weight = 1.0 / (it->sigma_rad(k) * it->sigma_rad(k));
      normal[static_cast<std::size_t>(k)] += weight * x * x.transpose();
      rhs[static_cast<std::size_t>(k)] += weight * v(k) * x;
    }
    rows.emplace_back(x, v);
  }
  Eigen::Vector3d a, b, var_a;
  for (int k = 0; k < 3; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(normal[uk]);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return r;
    const Eigen::Vector4d coef = ldlt.solve(rhs[uk]);
    const Eigen::Matrix4d inverse = ldlt.solve(Eigen::Matrix4d::Identity());
    double chi2 = 0.0;
    std::size_t n = 0;
    for (auto it = first; it != last; ++it, ++n) {
      const double e = (rows[n].second(k) - coef.dot(rows[n].first)) / it->sigma_rad(k);
      chi2 += e * e;
    }
    const double dof = static_cast<double>(rows.size()) - 4.0;
    a(k) = coef(0);
    b(k) = coef(1);
    var_a(k) = inverse(0, 0) * std::max(1.0, chi2 / dof);
  }
  BaseReference& ref = *r.reference;
  ref.ned_from_base =
      ref.ned_from_base * Eigen::AngleAxisd(a.norm(), a.norm() > 0.0 ? Eigen::Vector3d(a / a.norm())
                                                                     : Eigen::Vector3d::UnitX())
                              .toRotationMatrix();
  ref.rate_base_rad_s = b;
  ref.covariance_rad2 = var_a.asDiagonal();
  return r;
}

}  // namespace startrack::attitude
