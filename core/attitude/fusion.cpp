#include "core/attitude/fusion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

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
    j_rate += c->dt_s * j;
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

FusedAttitude fuse_heads(std::span<const HeadObservation> heads, std::int64_t fusion_utc_ns,
                         const std::optional<frames::AngularVelocity>& rate,
                         const FusionOptions& options) {
  options.validate();
  if (rate) {
    if (!rate->base_rad_s.allFinite())
      throw InputError("fusion body rate (from the caller) is not finite");
    check_covariance(rate->covariance_rad2_s2, "body rate covariance", "the caller");
  }
  FusedAttitude out;
  out.utc_ns = fusion_utc_ns;
  out.heads.resize(heads.size());

  // Stage 1: what needs no attitude (availability, stars, age, rate), then the alignment.
  std::vector<Candidate> candidates;
  for (std::size_t k = 0; k < heads.size(); ++k) {
    const HeadObservation& head = heads[k];
    const std::string source = head_source(head, k);
    check_rotation(head.base_from_head, source);
    check_covariance(head.installation_covariance_rad2, "installation covariance", source);
    HeadContribution& c = out.heads[k];
    c.head = head.head;
    c.stars = static_cast<int>(head.stars.size());
    c.dt_s = 1e-9 * static_cast<double>(fusion_utc_ns - head.utc_mid_exposure_ns);
    if (!head.unavailable.empty()) {
      c.outcome = HeadOutcome::kUnavailable;
      c.reason = head.unavailable;
      continue;
    }
    check_stars(head, source);
    if (c.stars < options.min_stars) {
      c.outcome = HeadOutcome::kTooFewStars;
      c.reason =
          std::to_string(c.stars) + " stars, fewer than " + std::to_string(options.min_stars);
      continue;
    }
    if (std::fabs(c.dt_s) > options.max_age_s) {
      c.outcome = HeadOutcome::kStale;
      c.reason = "frame " + fixed(c.dt_s, 3) + " s from the fusion time, more than " +
                 fixed(options.max_age_s, 3) + " s";
      continue;
    }
    if (!rate && std::fabs(c.dt_s) > options.simultaneous_s) {
      c.outcome = HeadOutcome::kNoRate;
      c.reason = "frame " + fixed(c.dt_s, 4) +
                 " s from the fusion time and no body rate to bring it there";
      continue;
    }
    Candidate candidate;
    candidate.index = k;
    candidate.dt_s = c.dt_s;
    candidate.installation_rad2 = head.installation_covariance_rad2;
    const Eigen::Matrix3d turn =
        (rate ? base_motion(rate->base_rad_s, c.dt_s) : Eigen::Matrix3d::Identity()) *
        head.base_from_head;
    candidate.stars.reserve(head.stars.size());
    for (const auto& s : head.stars) {
      candidate.stars.push_back({(turn * s.body).normalized(), s.reference, s.sigma_rad});
    }
    candidates.push_back(std::move(candidate));
  }

  // Stage 2: one kind of reference (apparent wins: it is the true attitude).
  const bool any_apparent = std::any_of(candidates.begin(), candidates.end(), [&](const auto& c) {
    return heads[c.index].apparent_references;
  });
  std::erase_if(candidates, [&](const Candidate& c) {
    if (heads[c.index].apparent_references == any_apparent) return false;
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
      why = "it and head '" + heads[other.index].head + "' disagree by chi-square " +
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

}  // namespace startrack::attitude
