#include "core/attitude/fusion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::attitude {
namespace {

std::string head_source(const HeadObservation& head, std::size_t index) {
  return "fusion head " + (head.head.empty() ? "#" + std::to_string(index) : "'" + head.head + "'");
}

void check_rotation(const Eigen::Matrix3d& r, const std::string& source) {
  if (!r.allFinite()) throw InputError("base_from_head (from " + source + ") is not finite");
  const double orthogonality =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(orthogonality < 1e-9)) {
    throw_bad_value("base_from_head: |R^T R - I|", orthogonality, source,
                    "is above 1e-9: not a rotation");
  }
  if (!(r.determinant() > 0.0)) {
    throw_bad_value("base_from_head: determinant", r.determinant(), source,
                    "is not +1: a reflection, not a rotation");
  }
}

void check_covariance(const Eigen::Matrix3d& c, std::string_view what, const std::string& source) {
  if (!c.allFinite()) throw InputError(std::string(what) + " (from " + source + ") is not finite");
  const double scale = std::max(c.cwiseAbs().maxCoeff(), 1e-300);
  const double asymmetry = (c - c.transpose()).cwiseAbs().maxCoeff();
  if (!(asymmetry <= 1e-9 * scale)) {
    throw_bad_value(std::string(what) + ": asymmetry", asymmetry, source,
                    "is above 1e-9 of its largest element: not a covariance");
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(c);
  if (!(eigen.eigenvalues().minCoeff() >= -1e-9 * scale)) {
    throw_bad_value(std::string(what) + ": smallest eigenvalue", eigen.eigenvalues().minCoeff(),
                    source, "is negative: not a covariance");
  }
}

void check_stars(const HeadObservation& head, const std::string& source) {
  for (std::size_t i = 0; i < head.stars.size(); ++i) {
    const VectorObservation& s = head.stars[i];
    const std::string where = source + ", star " + std::to_string(i);
    if (!(s.sigma_rad > 0.0) || !std::isfinite(s.sigma_rad))
      throw_bad_value("sigma_rad", s.sigma_rad, where, "must be positive and finite");
    if (!(std::fabs(s.body.norm() - 1.0) < 1e-6))
      throw_bad_value("|head direction|", s.body.norm(), where, "is not a unit vector");
    if (!(std::fabs(s.reference.norm() - 1.0) < 1e-6))
      throw_bad_value("|reference|", s.reference.norm(), where, "is not a unit vector");
  }
}

// `value` with `decimals` digits after the point.
std::string fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

// A head that passed the checks that need no attitude: its stars in the base frame at the
// fusion time, with the sigmas that enter the joint solution.
struct Candidate {
  std::size_t index = 0;  // into the input and the contributions
  double dt_s = 0.0;
  double rate_dt_s = 0.0;  // the dt the caller's rate turned it over (0: not by the rate)
  bool apparent_references = true;
  // Interpolated heads: C_h, the covariance of the head's attitude at the fusion time
  // (sum_j L_j^2 P_j), which replaces I_h^-1 in the joint covariance.
  std::optional<Eigen::Matrix3d> carried_covariance_rad2;
  Eigen::Matrix3d installation_rad2 = Eigen::Matrix3d::Zero();
  std::vector<VectorObservation> stars;                   // base frame, at the fusion time
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();  // I_h with the sigmas of `stars`
  double raw_variance_factor = 1.0;
  AttitudeSolution own;
  Eigen::Matrix3d own_covariance_rad2 = Eigen::Matrix3d::Zero();
};

Eigen::Matrix3d information_of(std::span<const VectorObservation> stars) {
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  for (const auto& o : stars) {
    information +=
        (Eigen::Matrix3d::Identity() - o.body * o.body.transpose()) / (o.sigma_rad * o.sigma_rad);
  }
  return information;
}

struct Joint {
  AttitudeSolution solution;
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();
};

// One weighted Wahba problem over the stars of `set`, with the covariance of the header.
Joint solve_joint(const std::vector<const Candidate*>& set,
                  const std::optional<frames::AngularVelocity>& rate) {
  std::vector<VectorObservation> all;
  for (const Candidate* c : set) all.insert(all.end(), c->stars.begin(), c->stars.end());
  Joint joint;
  joint.solution = solve_wahba(all);
  const Eigen::Matrix3d& p = joint.solution.covariance_rad2;
  joint.covariance_rad2 = p;
  Eigen::Matrix3d j_rate = Eigen::Matrix3d::Zero();
  for (const Candidate* c : set) {
    const Eigen::Matrix3d j = p * c->information;
    joint.covariance_rad2 += j * c->installation_rad2 * j.transpose();
    if (c->carried_covariance_rad2) {
      joint.covariance_rad2 +=
          j * (*c->carried_covariance_rad2 - c->information.inverse()) * j.transpose();
    }
    j_rate += c->rate_dt_s * j;
  }
  if (rate) joint.covariance_rad2 += j_rate * rate->covariance_rad2_s2 * j_rate.transpose();
  joint.covariance_rad2 = 0.5 * (joint.covariance_rad2 + joint.covariance_rad2.transpose());
  return joint;
}

double mahalanobis(const Eigen::Vector3d& d, const Eigen::Matrix3d& covariance) {
  return d.dot(covariance.ldlt().solve(d));
}

}  // namespace

void FusionOptions::validate() const {
  const char* source = "fusion options";
  if (min_stars < 2) throw_bad_value("min_stars", min_stars, source, "must be >= 2");
  if (!(max_age_s >= 0.0) || !std::isfinite(max_age_s))
    throw_bad_value("max_age_s", max_age_s, source, "must be finite and >= 0");
  if (!(simultaneous_s >= 0.0) || !std::isfinite(simultaneous_s))
    throw_bad_value("simultaneous_s", simultaneous_s, source, "must be finite and >= 0");
  if (!(max_residual_ratio > 0.0))
    throw_bad_value("max_residual_ratio", max_residual_ratio, source, "must be > 0");
  if (!(disagreement_chi2 > 0.0))
    throw_bad_value("disagreement_chi2", disagreement_chi2, source, "must be > 0");
  if (interpolation_frames < 3 || interpolation_frames > 4)
    throw_bad_value("interpolation_frames", interpolation_frames, source,
                    "must be 3 (quadratic) or 4 (cubic)");
}

const char* to_string(HeadAlignment alignment) {
  switch (alignment) {
    case HeadAlignment::kNone:
      return "none";
    case HeadAlignment::kRate:
      return "rate";
    case HeadAlignment::kInterpolated:
      return "interpolated";
  }
  return "unknown";
}

const char* to_string(HeadOutcome outcome) {
  switch (outcome) {
    case HeadOutcome::kUsed:
      return "used";
    case HeadOutcome::kUnavailable:
      return "unavailable";
    case HeadOutcome::kTooFewStars:
      return "too_few_stars";
    case HeadOutcome::kStale:
      return "stale";
    case HeadOutcome::kNoRate:
      return "no_rate";
    case HeadOutcome::kReferenceKind:
      return "reference_kind";
    case HeadOutcome::kNotDetermined:
      return "not_determined";
    case HeadOutcome::kResiduals:
      return "residuals";
    case HeadOutcome::kDisagrees:
      return "disagrees";
  }
  return "unknown";
}

std::vector<std::string> FusedAttitude::contributing() const {
  std::vector<std::string> out;
  for (const auto& h : heads) {
    if (h.outcome == HeadOutcome::kUsed) out.push_back(h.head);
  }
  return out;
}

Eigen::Matrix3d base_motion(const Eigen::Vector3d& omega_base_rad_s, double dt_s) {
  const Eigen::Vector3d phi = omega_base_rad_s * dt_s;
  const double angle = phi.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(-angle, phi / angle).toRotationMatrix();
}

frames::AngularVelocity mean_rate_between(std::span<const TimedAttitude> track,
                                          std::int64_t from_utc_ns, std::int64_t to_utc_ns) {
  if (track.size() < 2 || track.size() > 3) {
    throw_bad_value("attitude count", track.size(), "body rate from tracking", "must be 2 or 3");
  }
  if (from_utc_ns == to_utc_ns) {
    throw_bad_value("interval", 0, "body rate from tracking", "s: from and to are equal");
  }
  std::size_t newest = 0;
  for (std::size_t k = 0; k < track.size(); ++k) {
    check_covariance(track[k].covariance_rad2, "attitude covariance",
                     "body rate from tracking, attitude " + std::to_string(k));
    for (std::size_t j = 0; j < k; ++j) {
      if (track[j].utc_ns == track[k].utc_ns) {
        throw_bad_value("time", track[k].utc_ns, "body rate from tracking",
                        "ns appears twice: the rate is not determined");
      }
    }
    if (track[k].utc_ns > track[newest].utc_ns) newest = k;
  }
  const std::int64_t t_ref = track[newest].utc_ns;
  auto seconds = [&](std::int64_t t) { return 1e-9 * static_cast<double>(t - t_ref); };
  const double tau0 = seconds(from_utc_ns), tau1 = seconds(to_utc_ns);
  // Lagrange basis polynomial k of the track's times at tau.
  auto lagrange = [&](std::size_t k, double tau) {
    double value = 1.0;
    for (std::size_t j = 0; j < track.size(); ++j) {
      if (j == k) continue;
      const double tk = seconds(track[k].utc_ns), tj = seconds(track[j].utc_ns);
      value *= (tau - tj) / (tk - tj);
    }
    return value;
  };
  frames::AngularVelocity out;
  for (std::size_t k = 0; k < track.size(); ++k) {
    const double c = (lagrange(k, tau1) - lagrange(k, tau0)) / (tau1 - tau0);
    const Eigen::AngleAxisd relative(track[k].base_from_icrs *
                                     track[newest].base_from_icrs.transpose());
    const Eigen::Vector3d phi = -relative.angle() * relative.axis();
    out.base_rad_s += c * phi;
    out.covariance_rad2_s2 += c * c * track[k].covariance_rad2;
  }
  return out;
}

std::optional<std::int64_t> newest_frame_utc_ns(std::span<const HeadObservation> heads) {
  std::optional<std::int64_t> newest;
  for (const auto& h : heads) {
    if (!h.unavailable.empty()) continue;
    if (!newest || h.utc_mid_exposure_ns > *newest) newest = h.utc_mid_exposure_ns;
  }
  return newest;
}

namespace {

void check_rate(const std::optional<frames::AngularVelocity>& rate) {
  if (!rate) return;
  if (!rate->base_rad_s.allFinite())
    throw InputError("fusion body rate (from the caller) is not finite");
  check_covariance(rate->covariance_rad2_s2, "body rate covariance", "the caller");
}

// Stage 1 of one head frame: what needs no attitude (availability, stars, age, rate), then
// the alignment at the caller's rate. The contribution `c` says why when it returns nullopt.
std::optional<Candidate> candidate_of(const HeadObservation& head, std::size_t index,
                                      const std::string& source, std::int64_t fusion_utc_ns,
                                      const std::optional<frames::AngularVelocity>& rate,
                                      const FusionOptions& options, HeadContribution& c) {
  c.head = head.head;
  c.stars = static_cast<int>(head.stars.size());
  c.dt_s = 1e-9 * static_cast<double>(fusion_utc_ns - head.utc_mid_exposure_ns);
  if (!head.unavailable.empty()) {
    c.outcome = HeadOutcome::kUnavailable;
    c.reason = head.unavailable;
    return std::nullopt;
  }
  check_stars(head, source);
  if (c.stars < options.min_stars) {
    c.outcome = HeadOutcome::kTooFewStars;
    c.reason = std::to_string(c.stars) + " stars, fewer than " + std::to_string(options.min_stars);
    return std::nullopt;
  }
  if (std::fabs(c.dt_s) > options.max_age_s) {
    c.outcome = HeadOutcome::kStale;
    c.reason = "frame " + fixed(c.dt_s, 3) + " s from the fusion time, more than " +
               fixed(options.max_age_s, 3) + " s";
    return std::nullopt;
  }
  if (!rate && std::fabs(c.dt_s) > options.simultaneous_s) {
    c.outcome = HeadOutcome::kNoRate;
    c.reason =
        "frame " + fixed(c.dt_s, 4) + " s from the fusion time and no body rate to bring it there";
    return std::nullopt;
  }
  Candidate candidate;
  candidate.index = index;
  candidate.dt_s = c.dt_s;
  candidate.apparent_references = head.apparent_references;
  candidate.installation_rad2 = head.installation_covariance_rad2;
  if (rate) {
    candidate.rate_dt_s = c.dt_s;
    c.alignment = HeadAlignment::kRate;
  }
  const Eigen::Matrix3d turn =
      (rate ? base_motion(rate->base_rad_s, c.dt_s) : Eigen::Matrix3d::Identity()) *
      head.base_from_head;
  candidate.stars.reserve(head.stars.size());
  for (const auto& s : head.stars) {
    candidate.stars.push_back({(turn * s.body).normalized(), s.reference, s.sigma_rad});
  }
  return candidate;
}

// Stages 2-5 over the candidates of stage 1: one kind of reference, each head's own fit,
// the disagreement test, the joint solution. `out.heads` holds every head's contribution.
FusedAttitude finish(FusedAttitude out, std::vector<Candidate> candidates,
                     const std::optional<frames::AngularVelocity>& rate,
                     const FusionOptions& options) {
  // Stage 2: one kind of reference (apparent wins: it is the true attitude).
  const bool any_apparent = std::any_of(candidates.begin(), candidates.end(),
                                        [&](const auto& c) { return c.apparent_references; });
  std::erase_if(candidates, [&](const Candidate& c) {
    if (c.apparent_references == any_apparent) return false;
    out.heads[c.index].outcome = HeadOutcome::kReferenceKind;
    out.heads[c.index].reason =
        "catalog (J2000) references while other heads have apparent ones (no time?)";
    return true;
  });

  // Stage 3: each head's own fit: its residuals, its variance factor, its own attitude.
  std::vector<Candidate> fitted;
  for (Candidate& c : candidates) {
    HeadContribution& h = out.heads[c.index];
    AttitudeSolution own;
    try {
      own = solve_wahba(c.stars);
    } catch (const InputError&) {
      h.outcome = HeadOutcome::kNotDetermined;
      h.reason = "its stars are (anti)parallel: no attitude";
      continue;
    }
    const double dof = 2.0 * static_cast<double>(c.stars.size()) - 3.0;
    c.raw_variance_factor = own.chi_square / dof;
    h.variance_factor = c.raw_variance_factor;
    h.residual_ratio = std::sqrt(c.raw_variance_factor);
    if (h.residual_ratio > options.max_residual_ratio) {
      h.outcome = HeadOutcome::kResiduals;
      h.reason = "residuals " + fixed(h.residual_ratio, 2) + " x the stated noise (" +
                 fixed(own.residual_rms_arcsec, 2) + "\" RMS), above " +
                 fixed(options.max_residual_ratio, 2);
      continue;
    }
    if (options.scale_by_residuals && c.raw_variance_factor > 1.0) {
      const double scale = std::sqrt(c.raw_variance_factor);
      for (auto& s : c.stars) s.sigma_rad *= scale;
    }
    c.information = information_of(c.stars);
    const Joint alone = solve_joint({&c}, rate);
    c.own = alone.solution;
    c.own_covariance_rad2 = alone.covariance_rad2;
    h.base_from_icrs = c.own.sensor_from_reference;
    h.covariance_rad2 = c.own_covariance_rad2;
    fitted.push_back(std::move(c));
  }
  candidates = std::move(fitted);

  // Stage 4: heads whose attitude disagrees with the others' drop, the worst first.
  while (candidates.size() >= 2) {
    std::vector<double> chi2(candidates.size(), 0.0);
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      std::vector<const Candidate*> rest;
      for (std::size_t j = 0; j < candidates.size(); ++j) {
        if (j != i) rest.push_back(&candidates[j]);
      }
      const Joint others = solve_joint(rest, rate);
      const Eigen::Vector3d d = attitude_error_rad(candidates[i].own.sensor_from_reference,
                                                   others.solution.sensor_from_reference);
      chi2[i] = mahalanobis(d, candidates[i].own_covariance_rad2 + others.covariance_rad2);
      out.heads[candidates[i].index].disagreement_chi2 = chi2[i];
    }
    std::size_t worst =
        static_cast<std::size_t>(std::max_element(chi2.begin(), chi2.end()) - chi2.begin());
    if (!(chi2[worst] > options.disagreement_chi2)) break;
    std::string why = "its attitude is off the other heads' by chi-square " +
                      fixed(chi2[worst], 1) + " (3 dof), above " +
                      fixed(options.disagreement_chi2, 1);
    if (candidates.size() == 2) {
      // Two heads: the test is symmetric; the one whose own fit is worse goes.
      worst = candidates[0].raw_variance_factor >= candidates[1].raw_variance_factor ? 0 : 1;
      const Candidate& other = candidates[1 - worst];
      why = "it and head '" + out.heads[other.index].head + "' disagree by chi-square " +
            fixed(chi2[worst], 1) + " (3 dof), above " + fixed(options.disagreement_chi2, 1) +
            "; its own residuals are the larger";
    }
    out.heads[candidates[worst].index].outcome = HeadOutcome::kDisagrees;
    out.heads[candidates[worst].index].reason = why;
    candidates.erase(candidates.begin() + static_cast<std::ptrdiff_t>(worst));
  }

  // Stage 5: the joint solution over the heads left.
  if (candidates.empty()) {
    out.reason = "no head contributed:";
    for (const auto& h : out.heads) {
      out.reason += " " + (h.head.empty() ? std::string("(unnamed)") : h.head) + " " +
                    to_string(h.outcome) + ": " + h.reason + ";";
    }
    if (out.heads.empty())
      out.reason += " no heads given";
    else
      out.reason.pop_back();
    return out;
  }
  std::vector<const Candidate*> used;
  for (const auto& c : candidates) used.push_back(&c);
  const Joint joint = solve_joint(used, rate);
  out.valid = true;
  out.apparent_references = any_apparent;
  out.base_from_icrs = joint.solution.sensor_from_reference;
  out.covariance_rad2 = joint.covariance_rad2;
  out.star_covariance_rad2 = joint.solution.covariance_rad2;
  out.heads_used = static_cast<int>(used.size());
  out.residual_rms_arcsec = joint.solution.residual_rms_arcsec;
  out.chi_square = joint.solution.chi_square;
  std::size_t first = 0;
  for (const Candidate* c : used) {
    HeadContribution& h = out.heads[c->index];
    h.outcome = HeadOutcome::kUsed;
    h.reason.clear();
    double sum = 0.0;
    for (std::size_t i = 0; i < c->stars.size(); ++i) {
      const double r = joint.solution.residual_arcsec[first + i];
      sum += r * r;
    }
    h.residual_rms_arcsec = std::sqrt(sum / static_cast<double>(c->stars.size()));
    first += c->stars.size();
    out.stars += static_cast<int>(c->stars.size());
  }
  return out;
}

// One frame of a head history on its own: usable for the interpolation or not (why), its
// attitude in the base frame and covariance (sigmas scaled as stage 3 does).
struct FrameFit {
  std::string unusable;  // empty: usable
  double tau_s = 0.0;    // frame time - fusion time
  Eigen::Matrix3d base_from_icrs = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d covariance_rad2 = Eigen::Matrix3d::Zero();
};

FrameFit fit_frame(const HeadObservation& f, std::int64_t fusion_utc_ns,
                   const FusionOptions& options) {
  FrameFit fit;
  fit.tau_s = 1e-9 * static_cast<double>(f.utc_mid_exposure_ns - fusion_utc_ns);
  if (!f.unavailable.empty()) {
    fit.unusable = "unavailable: " + f.unavailable;
    return fit;
  }
  if (static_cast<int>(f.stars.size()) < options.min_stars) {
    fit.unusable = std::to_string(f.stars.size()) + " stars";
    return fit;
  }
  std::vector<VectorObservation> stars;
  stars.reserve(f.stars.size());
  for (const auto& s : f.stars) {
    stars.push_back({(f.base_from_head * s.body).normalized(), s.reference, s.sigma_rad});
  }
  AttitudeSolution own;
  try {
    own = solve_wahba(stars);
  } catch (const InputError&) {
    fit.unusable = "not determined";
    return fit;
  }
  const double factor = own.chi_square / (2.0 * static_cast<double>(stars.size()) - 3.0);
  if (std::sqrt(factor) > options.max_residual_ratio) {
    fit.unusable = "residuals " + fixed(std::sqrt(factor), 2) + " x the noise";
    return fit;
  }
  const double scale = options.scale_by_residuals ? std::max(1.0, factor) : 1.0;
  fit.base_from_icrs = own.sensor_from_reference;
  fit.covariance_rad2 = scale * information_of(stars).inverse();
  return fit;
}

// The nodes of the interpolation at tau = 0 among `taus` (frame time - fusion time, s, of
// usable frames within max_age_s): the nearest before and after, then the nearest others up to
// `count`; empty when there are not `count` or none on one side.
std::vector<std::size_t> interpolation_nodes(const std::vector<double>& taus, int count) {
  std::vector<std::size_t> order(taus.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return std::fabs(taus[a]) < std::fabs(taus[b]); });
  std::vector<std::size_t> nodes;
  auto first_with = [&](auto&& pred) {
    for (std::size_t i : order) {
      if (pred(taus[i])) return std::optional<std::size_t>(i);
    }
    return std::optional<std::size_t>();
  };
  const auto before = first_with([](double t) { return t < 0.0; });
  const auto after = first_with([](double t) { return t > 0.0; });
  if (!before || !after || static_cast<int>(taus.size()) < count) return nodes;
  nodes = {*before, *after};
  for (std::size_t i : order) {
    if (static_cast<int>(nodes.size()) >= count) break;
    if (i != *before && i != *after) nodes.push_back(i);
  }
  if (static_cast<int>(nodes.size()) < count) nodes.clear();
  return nodes;
}

}  // namespace

FusedAttitude fuse_heads(std::span<const HeadObservation> heads, std::int64_t fusion_utc_ns,
                         const std::optional<frames::AngularVelocity>& rate,
                         const FusionOptions& options) {
  options.validate();
  check_rate(rate);
  FusedAttitude out;
  out.utc_ns = fusion_utc_ns;
  out.heads.resize(heads.size());
  std::vector<Candidate> candidates;
  for (std::size_t k = 0; k < heads.size(); ++k) {
    const HeadObservation& head = heads[k];
    const std::string source = head_source(head, k);
    check_rotation(head.base_from_head, source);
    check_covariance(head.installation_covariance_rad2, "installation covariance", source);
    auto candidate = candidate_of(head, k, source, fusion_utc_ns, rate, options, out.heads[k]);
    if (candidate) candidates.push_back(std::move(*candidate));
  }
  return finish(std::move(out), std::move(candidates), rate, options);
}

FusedAttitude fuse_head_histories(std::span<const HeadHistory> heads, std::int64_t fusion_utc_ns,
                                  const std::optional<frames::AngularVelocity>& rate,
                                  const FusionOptions& options) {
  options.validate();
  check_rate(rate);
  FusedAttitude out;
  out.utc_ns = fusion_utc_ns;
  out.heads.resize(heads.size());
  std::vector<Candidate> candidates;
  for (std::size_t k = 0; k < heads.size(); ++k) {
    const std::vector<HeadObservation>& frames = heads[k].frames;
    HeadContribution& c = out.heads[k];
    if (frames.empty()) {
      c.outcome = HeadOutcome::kUnavailable;
      c.reason = "no frames";
      continue;
    }
    const std::string head_id = frames.front().head;
    for (std::size_t j = 0; j < frames.size(); ++j) {
      const std::string source = head_source(frames[j], k) + ", frame " + std::to_string(j);
      if (frames[j].head != head_id) {
        throw InputError("fusion head history #" + std::to_string(k) + ": frame " +
                         std::to_string(j) + " is of head '" + frames[j].head + "', frame 0 of '" +
                         head_id + "': one history per head");
      }
      check_rotation(frames[j].base_from_head, source);
      check_covariance(frames[j].installation_covariance_rad2, "installation covariance", source);
      if (frames[j].unavailable.empty()) check_stars(frames[j], source);
    }
    std::vector<FrameFit> fits;
    fits.reserve(frames.size());
    for (const auto& f : frames) fits.push_back(fit_frame(f, fusion_utc_ns, options));
    // The usable frame nearest the fusion time decides the kind of references; without any,
    // the newest frame says why the head drops.
    std::optional<std::size_t> nearest;
    for (std::size_t j = 0; j < fits.size(); ++j) {
      if (!fits[j].unusable.empty()) continue;
      if (!nearest || std::fabs(fits[j].tau_s) < std::fabs(fits[*nearest].tau_s)) nearest = j;
    }
    if (!nearest) {
      std::size_t newest = 0;
      for (std::size_t j = 1; j < frames.size(); ++j) {
        if (frames[j].utc_mid_exposure_ns > frames[newest].utc_mid_exposure_ns) newest = j;
      }
      auto candidate = candidate_of(frames[newest], k, head_source(frames[newest], k),
                                    fusion_utc_ns, rate, options, c);
      if (candidate) candidates.push_back(std::move(*candidate));  // then dropped by stage 3
      continue;
    }
    const HeadObservation& near_frame = frames[*nearest];
    const std::string source = head_source(near_frame, k);
    if (std::fabs(fits[*nearest].tau_s) <= options.simultaneous_s) {
      auto candidate = candidate_of(near_frame, k, source, fusion_utc_ns, rate, options, c);
      if (candidate) candidates.push_back(std::move(*candidate));
      continue;
    }
    std::vector<std::size_t> eligible;
    std::vector<double> taus;
    for (std::size_t j = 0; j < fits.size(); ++j) {
      if (!fits[j].unusable.empty() || std::fabs(fits[j].tau_s) > options.max_age_s) continue;
      if (frames[j].apparent_references != near_frame.apparent_references) continue;
      eligible.push_back(j);
      taus.push_back(fits[j].tau_s);
    }
    const std::vector<std::size_t> nodes = interpolation_nodes(taus, options.interpolation_frames);
    if (nodes.empty()) {
      // No interpolation: the caller's rate, or the head drops (candidate_of says which).
      auto candidate = candidate_of(near_frame, k, source, fusion_utc_ns, rate, options, c);
      if (candidate) {
        candidates.push_back(std::move(*candidate));
      } else if (c.outcome == HeadOutcome::kNoRate) {
        c.reason += "; " + std::to_string(eligible.size()) + " usable frame(s) within " +
                    fixed(options.max_age_s, 3) + " s, " +
                    std::to_string(options.interpolation_frames) +
                    " with one on each side of the fusion time needed to interpolate";
      }
      continue;
    }
    // The reference frame: the node nearest the fusion time (nodes are sorted so: the nearest
    // of before/after is one of the first two).
    std::size_t ref = eligible[nodes[0]];
    double lead_s = 0.0;
    for (std::size_t n : nodes) {
      if (std::fabs(fits[eligible[n]].tau_s) < std::fabs(fits[ref].tau_s)) ref = eligible[n];
      lead_s = std::max(lead_s, fits[eligible[n]].tau_s);
    }
    // phi_j: frame j relative to the reference, base_from_icrs_j = exp(-[phi_j x]) base_ref;
    // phi(0) = sum_j L_j(0) phi_j, C = sum_j L_j(0)^2 P_j.
    Eigen::Vector3d phi = Eigen::Vector3d::Zero();
    Eigen::Matrix3d carried = Eigen::Matrix3d::Zero();
    for (std::size_t a : nodes) {
      double weight = 1.0;
      for (std::size_t b : nodes) {
        if (b != a) weight *= (0.0 - taus[b]) / (taus[a] - taus[b]);
      }
      const FrameFit& fit = fits[eligible[a]];
      const Eigen::AngleAxisd relative(fit.base_from_icrs * fits[ref].base_from_icrs.transpose());
      phi += weight * (-relative.angle() * relative.axis());
      carried += weight * weight * fit.covariance_rad2;
    }
    c.head = near_frame.head;
    c.stars = static_cast<int>(frames[ref].stars.size());
    c.dt_s = -fits[ref].tau_s;
    c.alignment = HeadAlignment::kInterpolated;
    c.interpolation_frames = static_cast<int>(nodes.size());
    c.lead_s = lead_s;
    Candidate candidate;
    candidate.index = k;
    candidate.dt_s = c.dt_s;
    candidate.apparent_references = frames[ref].apparent_references;
    candidate.installation_rad2 = frames[ref].installation_covariance_rad2;
    candidate.carried_covariance_rad2 = 0.5 * (carried + carried.transpose());
    const Eigen::Matrix3d turn = base_motion(phi, 1.0) * frames[ref].base_from_head;
    for (const auto& s : frames[ref].stars) {
      candidate.stars.push_back({(turn * s.body).normalized(), s.reference, s.sigma_rad});
    }
    candidates.push_back(std::move(candidate));
  }
  return finish(std::move(out), std::move(candidates), rate, options);
}

std::optional<std::int64_t> interpolation_fusion_utc_ns(std::span<const HeadHistory> heads,
                                                        const FusionOptions& options) {
  options.validate();
  auto available = [&](const HeadObservation& f) {
    return f.unavailable.empty() && static_cast<int>(f.stars.size()) >= options.min_stars;
  };
  std::optional<std::int64_t> newest;
  for (const auto& h : heads) {
    for (const auto& f : h.frames) {
      if (available(f) && (!newest || f.utc_mid_exposure_ns > *newest))
        newest = f.utc_mid_exposure_ns;
    }
  }
  if (!newest) return std::nullopt;
  const auto age_ns = static_cast<std::int64_t>(std::llround(options.max_age_s * 1e9));
  const auto simultaneous_ns =
      static_cast<std::int64_t>(std::llround(options.simultaneous_s * 1e9));
  std::vector<const HeadHistory*> live;
  std::vector<std::int64_t> times;
  for (const auto& h : heads) {
    bool is_live = false;
    for (const auto& f : h.frames) {
      if (!available(f)) continue;
      if (f.utc_mid_exposure_ns >= *newest - age_ns) is_live = true;
      times.push_back(f.utc_mid_exposure_ns);
    }
    if (is_live) live.push_back(&h);
  }
  std::sort(times.begin(), times.end(), std::greater<>());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  for (const std::int64_t t : times) {
    const bool every = std::all_of(live.begin(), live.end(), [&](const HeadHistory* h) {
      int near = 0;
      bool before = false, after = false;
      for (const auto& f : h->frames) {
        if (!available(f)) continue;
        const std::int64_t d = f.utc_mid_exposure_ns - t;
        if (std::abs(d) <= simultaneous_ns) return true;
        if (std::abs(d) > age_ns) continue;
        ++near;
        before = before || d < 0;
        after = after || d > 0;
      }
      return before && after && near >= options.interpolation_frames;
    });
    if (every) return t;
  }
  return std::nullopt;
}

}  // namespace startrack::attitude
