#include "core/ident/false_match.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/common/units.hpp"

namespace startrack::ident {

double binomial_upper_tail(int k, int n, double p) {
  if (k <= 0) return 1.0;
  if (k > n) return 0.0;
  if (p <= 0.0) return 0.0;
  if (p >= 1.0) return 1.0;
  const double log_p = std::log(p);
  const double log_q = std::log1p(-p);
  const double log_n_fact = std::lgamma(n + 1.0);
  // Terms decrease beyond the mode; sum from k upwards with a max-shift for stability.
  double log_max = -1e300;
  std::vector<double> logs;
  logs.reserve(static_cast<std::size_t>(n - k + 1));
  for (int j = k; j <= n; ++j) {
    const double t =
        log_n_fact - std::lgamma(j + 1.0) - std::lgamma(n - j + 1.0) + j * log_p + (n - j) * log_q;
    logs.push_back(t);
    log_max = std::max(log_max, t);
  }
  double sum = 0.0;
  for (double t : logs) sum += std::exp(t - log_max);
  return std::min(1.0, std::exp(log_max) * sum);
}

double false_match_probability(const ChanceMatchInput& in) {
  if (in.detector_area_px2 <= 0.0) return 1.0;
  const double p = std::min(1.0, in.predicted_stars * kPi * in.match_radius_px *
                                     in.match_radius_px / in.detector_area_px2);
  return std::min(1.0, std::max(1.0, in.hypotheses) *
                           binomial_upper_tail(in.matched, in.tested_image_stars, p));
}

double sequential_hypotheses(int index, int cap) {
  const int n = std::max(1, cap);
  // H(n) exactly for small n, else its upper bound ln n + gamma + 1 / (2n) (within 1e-5 at
  // n = 20, so the factor is never smaller than the exact one).
  double harmonic = 0.0;
  if (n <= 20) {
    for (int i = 1; i <= n; ++i) harmonic += 1.0 / i;
  } else {
    harmonic = std::log(static_cast<double>(n)) + 0.5772156649015329 + 0.5 / n;
  }
  return std::clamp(index, 1, n) * harmonic;
}

double combined_p_value(double p1, double p2) {
  const double t = std::clamp(p1, 0.0, 1.0) * std::clamp(p2, 0.0, 1.0);
  if (!(t > 0.0)) return 0.0;
  return std::min(1.0, t * (1.0 - std::log(t)));
}

}  // namespace startrack::ident
