#pragma once
// The false-match probability model (docs/identification.md).
//
// Null hypothesis: the candidate attitude is wrong, so the image stars fall on the detector
// independently of the predicted catalog stars. Then each of the n tested image stars lands
// within r px of one of the m predicted stars with probability p = min(1, m pi r^2 / A)
// (A = detector area in px^2), and the number of chance matches is Binomial(n, p). The
// probability that a wrong attitude matches k or more is the binomial upper tail, and the
// number of hypotheses that could have been tested multiplies it (Bonferroni).

#include <cstddef>

namespace startrack::ident {

// P(X >= k) for X ~ Binomial(n, p); exact sum in log space, no underflow to 0 above 1e-300.
double binomial_upper_tail(int k, int n, double p);

struct ChanceMatchInput {
  int tested_image_stars = 0;    // n
  int matched = 0;               // k
  int predicted_stars = 0;       // m
  double match_radius_px = 0.0;  // r
  double detector_area_px2 = 0.0;
  double hypotheses = 1.0;  // Bonferroni factor (database patterns for lost-in-space)
};

// min(1, hypotheses * P(X >= k)).
double false_match_probability(const ChanceMatchInput& in);

// The Bonferroni factor of the index-th hypothesis (1-based) of a search that tests at most
// `cap` of them in a fixed order and stops at the first accepted: index x H(cap), H the
// harmonic number. Accepting hypothesis h when its own chance probability P_h is <=
// alpha / (h H(cap)) spends alpha / (h H(cap)) on it, and these sum to <= alpha over the
// cap, so a wrong match is accepted with probability <= alpha (union bound; no independence
// between hypotheses needed). The reported false-match probability h H(cap) P_h is the
// smallest alpha at which h would be accepted. Cheaper than the uniform cap x P_h for the
// first cap / H(cap) hypotheses (1900 of 20000), where the brightest-first search finds a
// right match; for cap = 20000, H = 10.48.
double sequential_hypotheses(int index, int cap);

// Fisher's combination of two independent p-values: P(U1 U2 <= t) = t (1 - ln t) for t =
// p1 p2 (U1, U2 uniform; conservative for p-values that are only bounded by the uniform, as
// binomial tails are). Used for the bright and the faint verification of one attitude.
double combined_p_value(double p1, double p2);

}  // namespace startrack::ident
