#include "core/ident/identifier.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <sstream>

#include <Eigen/Geometry>

#include "core/attitude/apparent_directions.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"
#include "core/ident/false_match.hpp"
#include "core/ident/pattern_shape.hpp"

namespace startrack::ident {
namespace {

struct Prediction {
  std::uint32_t db_star;
  double x_px, y_px;
};

// Catalog stars predicted on the detector for attitude R and camera, bright first, at most
// `limit` of them. A star predicted within `blend_px` of a brighter predicted star is left
// out: the two are one blob for the extractor, and naming the blob is only safe as the
// brighter star.
void predict(const PatternDatabase& db, const Eigen::Matrix3d& r, const PinholeCamera& camera,
             std::size_t limit, double blend_px, std::vector<std::uint32_t>& cone,
             std::vector<Prediction>& out, std::vector<Prediction>& all) {
  out.clear();
  all.clear();
  const Eigen::Vector3d boresight = r.row(2).transpose();
  db.cone(boresight, std::min(kPi / 2, camera.half_diagonal_rad() * 1.02 + 1e-4),
          db.header().mag_limit, cone);
  const double blend2 = blend_px * blend_px;
  for (std::uint32_t i : cone) {
    double x = 0.0, y = 0.0;
    if (!camera.project(r * db.star_unit(i), x, y) || !camera.on_detector(x, y)) continue;
    all.push_back({i, x, y});
    if (out.size() >= limit) continue;
    bool blended = false;
    for (const auto& p : out) {
      if ((p.x_px - x) * (p.x_px - x) + (p.y_px - y) * (p.y_px - y) < blend2) {
        blended = true;
        break;
      }
    }
    if (blended) continue;
    out.push_back({i, x, y});
  }
}

// Greedy association, predictions bright first, each to its nearest free image star within
// radius_px, kept only when no other catalog star (`all` projected ones) lies within
// radius_px of that image star too (an ambiguous star is left unmatched: a missing star next
// to a visible neighbour must not be named as the neighbour). `image` holds indices into
// `stars` (the tested subset).
std::vector<StarMatch> associate(std::span<const Prediction> predicted,
                                 std::span<const Prediction> all, std::span<const ImageStar> stars,
                                 std::span<const int> image, double radius_px) {
  std::vector<StarMatch> matches;
  std::vector<char> used(image.size(), 0);
  const double r2 = radius_px * radius_px;
  for (const auto& p : predicted) {
    int best = -1;
    double best_d2 = r2;
    for (std::size_t j = 0; j < image.size(); ++j) {
      if (used[j]) continue;
      const ImageStar& s = stars[static_cast<std::size_t>(image[j])];
      const double d2 =
          (s.x_px - p.x_px) * (s.x_px - p.x_px) + (s.y_px - p.y_px) * (s.y_px - p.y_px);
      if (d2 <= best_d2) {
        best_d2 = d2;
        best = static_cast<int>(j);
      }
    }
    if (best >= 0) {
      const ImageStar& s = stars[static_cast<std::size_t>(image[static_cast<std::size_t>(best)])];
      bool ambiguous = false;
      for (const auto& q : all) {
        if (q.db_star != p.db_star &&
            (s.x_px - q.x_px) * (s.x_px - q.x_px) + (s.y_px - q.y_px) * (s.y_px - q.y_px) <= r2) {
          ambiguous = true;
          break;
        }
      }
      if (ambiguous) continue;
      used[static_cast<std::size_t>(best)] = 1;
      matches.push_back({image[static_cast<std::size_t>(best)], p.db_star});
    }
  }
  return matches;
}

// Refits attitude (and, when fit_focal, the focal length) to the matches, unit weights.
bool refit(const PatternDatabase& db, std::span<const ImageStar> stars,
           std::span<const StarMatch> matches, bool fit_focal, PinholeCamera& camera,
           Eigen::Matrix3d& r) {
  if (matches.size() < 3) return false;
  std::vector<attitude::VectorObservation> obs(matches.size());
  for (int iteration = 0; iteration < (fit_focal ? 3 : 1); ++iteration) {
    for (std::size_t i = 0; i < matches.size(); ++i) {
      const ImageStar& s = stars[static_cast<std::size_t>(matches[i].image_index)];
      obs[i] = {camera.direction(s.x_px, s.y_px), db.star_unit(matches[i].db_star),
                1.0 / camera.focal_px};
    }
    try {
      r = attitude::solve_wahba(obs).sensor_from_reference;
    } catch (const InputError&) {
      return false;
    }
    if (!fit_focal) break;
    double num = 0.0, den = 0.0;
    for (const auto& m : matches) {
      const ImageStar& s = stars[static_cast<std::size_t>(m.image_index)];
      const Eigen::Vector3d v = r * db.star_unit(m.db_star);
      if (!(v.z() > 1e-6)) return false;
      const double u = v.x() / v.z(), w = v.y() / v.z();
      num += (s.x_px - camera.cx_px) * u + (s.y_px - camera.cy_px) * w;
      den += u * u + w * w;
    }
    if (!(den > 0.0) || !(num > 0.0)) return false;
    camera.focal_px = num / den;
  }
  return true;
}

// The faint-detection test of a candidate attitude (docs/identification.md, "Faint
// verification"). Catalog stars predicted on the detector that the bright verification did
// not match (and that are neither blended with another prediction nor within 2 r of a tested
// image star, whose own light or fragments would be no independent evidence) are looked up
// among the faint detections (below the point-source SNR cut, none of them a tested star,
// none within 2 r of one). Null hypothesis: the attitude is wrong, so each such prediction
// falls at a place unrelated to the faint detections, and has one within r with probability
// q <= N pi r^2 / A (N faint detections considered, A the detector area: the union bound over
// the detections, whatever their arrangement); the count of predictions that find one is
// then at most Binomial(m, q) in its upper tail. The faint detections hold the hot pixels and
// noise peaks that passed the shape test: their density is what q is made of.
struct FaintEvidence {
  int predicted = 0;  // m
  int matched = 0;    // k
  double p_value = 1.0;
};

FaintEvidence faint_evidence(std::span<const Prediction> all, std::span<const StarMatch> matches,
                             std::span<const ImageStar> stars, std::span<const int> tested,
                             std::span<const ImageStar> faint, const PinholeCamera& camera,
                             double radius_px) {
  FaintEvidence out;
  const double r2 = radius_px * radius_px;
  const double exclusion2 = 4.0 * r2;  // (2 r)^2
  auto d2 = [](double ax, double ay, double bx, double by) {
    return (ax - bx) * (ax - bx) + (ay - by) * (ay - by);
  };
  auto near_tested = [&](double x, double y) {
    for (const int i : tested) {
      const ImageStar& s = stars[static_cast<std::size_t>(i)];
      if (d2(s.x_px, s.y_px, x, y) < exclusion2) return true;
    }
    return false;
  };
  std::vector<const ImageStar*> detections;
  for (const ImageStar& f : faint) {
    if (!near_tested(f.x_px, f.y_px)) detections.push_back(&f);
  }
  std::vector<char> used(detections.size(), 0);
  for (std::size_t i = 0; i < all.size(); ++i) {
    const Prediction& p = all[i];
    const bool matched = std::any_of(matches.begin(), matches.end(),
                                     [&](const StarMatch& m) { return m.db_star == p.db_star; });
    if (matched || near_tested(p.x_px, p.y_px)) continue;
    bool blended = false;
    for (std::size_t j = 0; j < all.size() && !blended; ++j) {
      blended = j != i && d2(all[j].x_px, all[j].y_px, p.x_px, p.y_px) < exclusion2;
    }
    if (blended) continue;
    ++out.predicted;
    for (std::size_t j = 0; j < detections.size(); ++j) {
      if (!used[j] && d2(detections[j]->x_px, detections[j]->y_px, p.x_px, p.y_px) <= r2) {
        used[j] = 1;
        ++out.matched;
        break;
      }
    }
  }
  const double area_px2 = static_cast<double>(camera.width_px) * camera.height_px;
  const double q =
      std::min(1.0, static_cast<double>(detections.size()) * kPi * r2 / std::max(area_px2, 1.0));
  out.p_value = binomial_upper_tail(out.matched, out.predicted, q);
  return out;
}

struct Verification {
  bool ok = false;
  double false_match_probability = 1.0;
  int faint_predicted = 0, faint_matched = 0;
  Eigen::Matrix3d r;
  PinholeCamera camera;
  std::vector<StarMatch> matches;
};

// Predict, associate, refit, re-associate at the final radius, and score.
Verification verify(const PatternDatabase& db, std::span<const ImageStar> stars,
                    std::span<const int> tested, std::span<const ImageStar> faint,
                    Eigen::Matrix3d r, PinholeCamera camera, bool fit_focal, double first_radius_px,
                    double final_radius_px, double max_radius_px, int assumed_matches,
                    double hypotheses, std::vector<std::uint32_t>& cone,
                    std::vector<Prediction>& predicted) {
  Verification v;
  const std::size_t limit = std::max<std::size_t>(2 * tested.size(), 20);
  double radius = first_radius_px;
  std::vector<StarMatch> matches;
  std::vector<Prediction> all;
  for (int round = 0; round < 3; ++round) {
    predict(db, r, camera, limit, 2.0 * final_radius_px, cone, predicted, all);
    matches = associate(predicted, all, stars, tested, radius);
    if (static_cast<int>(matches.size()) < std::max(4, assumed_matches)) return v;
    if (!refit(db, stars, matches, fit_focal, camera, r)) return v;
    radius = std::max(final_radius_px, radius * 0.4);
  }
  // The final radius adapts to the scatter actually seen: 5 sigma of the residuals (robust:
  // for a 2-D Gaussian the median distance is 1.177 sigma), at least 1 px, at most the
  // configured radius. A tight radius makes a false star on a missing star's place rarer.
  predict(db, r, camera, limit, 2.0 * final_radius_px, cone, predicted, all);
  matches = associate(predicted, all, stars, tested, final_radius_px);
  if (matches.size() < 4 || !refit(db, stars, matches, fit_focal, camera, r)) return v;
  std::vector<double> distances;
  for (const auto& m : matches) {
    double x = 0.0, y = 0.0;
    const ImageStar& s = stars[static_cast<std::size_t>(m.image_index)];
    if (camera.project(r * db.star_unit(m.db_star), x, y)) {
      distances.push_back(std::hypot(s.x_px - x, s.y_px - y));
    }
  }
  std::nth_element(distances.begin(), distances.begin() + static_cast<long>(distances.size() / 2),
                   distances.end());
  const double sigma_px =
      distances.empty() ? final_radius_px : distances[distances.size() / 2] / 1.177;
  final_radius_px = std::clamp(5.0 * sigma_px, std::min(1.0, final_radius_px), final_radius_px);
  predict(db, r, camera, limit, 2.0 * final_radius_px, cone, predicted, all);
  matches = associate(predicted, all, stars, tested, final_radius_px);
  if (matches.size() < 4 || !refit(db, stars, matches, fit_focal, camera, r)) return v;
  ChanceMatchInput chance;
  chance.tested_image_stars = static_cast<int>(tested.size()) - assumed_matches;
  chance.matched = static_cast<int>(matches.size()) - assumed_matches;
  chance.predicted_stars = static_cast<int>(predicted.size());
  chance.match_radius_px = final_radius_px;
  chance.detector_area_px2 = static_cast<double>(camera.width_px) * camera.height_px;
  chance.hypotheses = 1.0;
  const double bright_p = chance.matched <= 0 ? 1.0 : false_match_probability(chance);
  if (faint.empty()) {
    v.false_match_probability = std::min(1.0, std::max(1.0, hypotheses) * bright_p);
  } else {
    // The faint detections the catalog predicts: independent evidence (other catalog stars,
    // other detections), combined with the bright test by Fisher's rule for two p-values.
    predict(db, r, camera, limit, 2.0 * final_radius_px, cone, predicted, all);
    const double faint_radius_px =
        std::clamp(2.0 * final_radius_px, std::min(1.5, max_radius_px), max_radius_px);
    const FaintEvidence evidence =
        faint_evidence(all, matches, stars, tested, faint, camera, faint_radius_px);
    v.faint_predicted = evidence.predicted;
    v.faint_matched = evidence.matched;
    v.false_match_probability =
        std::min(1.0, std::max(1.0, hypotheses) * combined_p_value(bright_p, evidence.p_value));
  }
  v.ok = true;
  v.r = r;
  v.camera = camera;
  v.matches = std::move(matches);
  return v;
}

// True when enough of the pattern stars outside the candidate have a catalog star within
// radius_px of where the candidate attitude puts them on the sky: 2 of >= 6, 1 of 1-5.
bool others_match(const PatternDatabase& db, std::span<const ImageStar> stars,
                  std::span<const int> pattern_stars,
                  const std::array<std::size_t, 4>& in_candidate, const Eigen::Matrix3d& r,
                  const PinholeCamera& camera, double radius_px, std::vector<std::uint32_t>& cone) {
  std::size_t others = 0;
  int hits = 0;
  for (std::size_t i = 0; i < pattern_stars.size(); ++i) {
    if (std::find(in_candidate.begin(), in_candidate.end(), i) != in_candidate.end()) continue;
    ++others;
    const ImageStar& s = stars[static_cast<std::size_t>(pattern_stars[i])];
    const Eigen::Vector3d sky = r.transpose() * camera.direction(s.x_px, s.y_px);
    db.cone(sky, radius_px / camera.focal_px, db.header().mag_limit, cone);
    if (!cone.empty()) ++hits;
  }
  // A sparse list (fewer than 6 others: a frame of 5-6 real stars among false detections)
  // leaves a right candidate 1 other real star at most; the screen only saves time (the full
  // verification decides), so it then asks for 1.
  const int required = others >= 6 ? 2 : (others >= 1 ? 1 : 0);
  return hits >= required;
}

std::vector<int> by_brightness(std::span<const ImageStar> stars) {
  std::vector<int> order;
  for (std::size_t i = 0; i < stars.size(); ++i) {
    const auto& s = stars[i];
    if (std::isfinite(s.x_px) && std::isfinite(s.y_px) && std::isfinite(s.flux)) {
      order.push_back(static_cast<int>(i));
    }
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return stars[static_cast<std::size_t>(a)].flux > stars[static_cast<std::size_t>(b)].flux;
  });
  return order;
}

constexpr std::array<std::array<int, 4>, 24> kPermutations = [] {
  std::array<std::array<int, 4>, 24> out{};
  std::array<int, 4> p{0, 1, 2, 3};
  int n = 0;
  do {
    out[static_cast<std::size_t>(n++)] = p;
  } while (std::next_permutation(p.begin(), p.end()));
  return out;
}();

}  // namespace

const char* to_string(IdentificationMode mode) {
  switch (mode) {
    case IdentificationMode::kLostInSpace:
      return "lost-in-space";
    case IdentificationMode::kTracking:
      return "tracking";
  }
  return "unknown";
}

Identification identify_lost_in_space(const PatternDatabase& db, std::span<const ImageStar> stars,
                                      int width_px, int height_px, const IdentifyOptions& options,
                                      std::span<const ImageStar> faint) {
  if (width_px <= 0 || height_px <= 0) {
    throw_bad_value("detector size", std::to_string(width_px) + "x" + std::to_string(height_px),
                    "identification input", "must be positive");
  }
  Identification result;
  result.mode = IdentificationMode::kLostInSpace;
  const std::vector<int> order = by_brightness(stars);
  if (order.size() < 4) {
    result.reason = "fewer than 4 usable stars (" + std::to_string(order.size()) + ")";
    return result;
  }
  const DbHeader& h = db.header();
  const double tolerance =
      options.ratio_tolerance > 0.0 ? options.ratio_tolerance : h.ratio_tolerance;
  const int bins = static_cast<int>(h.ratio_bins);

  // Pattern stars: the brightest, skipping any closer to a brighter one than the database's
  // minimum separation would allow (merged doubles), as the builder did.
  const double size_px = std::max(width_px, height_px);
  const double min_sep_px = 0.02 * size_px;
  std::vector<int> pattern_stars;
  for (int i : order) {
    const ImageStar& s = stars[static_cast<std::size_t>(i)];
    bool crowded = false;
    for (int j : pattern_stars) {
      const ImageStar& t = stars[static_cast<std::size_t>(j)];
      if (std::hypot(s.x_px - t.x_px, s.y_px - t.y_px) < min_sep_px) crowded = true;
    }
    if (!crowded) pattern_stars.push_back(i);
    if (static_cast<int>(pattern_stars.size()) >= options.pattern_image_stars) break;
  }
  const std::vector<int> tested(
      order.begin(),
      order.begin() + static_cast<long>(std::min<std::size_t>(
                          order.size(), static_cast<std::size_t>(options.verify_image_stars))));
  if (pattern_stars.size() < 4) {
    result.reason = "fewer than 4 separated stars for a pattern";
    return result;
  }

  // Bonferroni factor of the false-match bound: the search tests at most max_candidates
  // hypotheses (database patterns matching an image pattern's shape and scale), in a fixed
  // order (brightest image stars first), and stops at the first accepted; the candidate
  // index-th spends its own share of the bound (false_match.hpp, sequential_hypotheses), so
  // the bound holds over the whole search whatever the database's size.
  const int candidate_cap = std::max(1, options.max_candidates);

  // Field-of-view hypotheses (larger detector dimension).
  std::vector<double> fovs;
  if (options.fov_estimate_rad > 0.0) {
    fovs.push_back(options.fov_estimate_rad);
  } else {
    const double mid = std::sqrt(h.fov_min_rad * h.fov_max_rad);
    fovs.push_back(mid);
    for (double f = mid * 1.25; f < h.fov_max_rad * 1.25; f *= 1.25) fovs.push_back(f);
    for (double f = mid / 1.25; f > h.fov_min_rad / 1.25; f /= 1.25) fovs.push_back(f);
  }
  const double fov_lo = options.fov_estimate_rad > 0.0
                            ? options.fov_estimate_rad * (1.0 - options.fov_tolerance)
                            : h.fov_min_rad / 1.3;
  const double fov_hi = options.fov_estimate_rad > 0.0
                            ? options.fov_estimate_rad * (1.0 + options.fov_tolerance)
                            : h.fov_max_rad * 1.3;

  std::vector<std::uint32_t> cone;
  std::vector<Prediction> predicted;
  double best_rejected = 1.0;
  const std::size_t n = pattern_stars.size();
  for (double fov_guess : fovs) {
    const PinholeCamera guess = PinholeCamera::centred(
        width_px, height_px, PinholeCamera::focal_for_fov(width_px, height_px, fov_guess));
    std::vector<Eigen::Vector3d> vectors;
    for (int i : pattern_stars) {
      const ImageStar& s = stars[static_cast<std::size_t>(i)];
      vectors.push_back(guess.direction(s.x_px, s.y_px));
    }
    // Combinations in order of their faintest member, so the brightest are tried first.
    for (std::size_t d = 3; d < n; ++d)
      for (std::size_t c = 2; c < d; ++c)
        for (std::size_t b = 1; b < c; ++b)
          for (std::size_t a = 0; a < b; ++a) {
            const std::array<std::size_t, 4> idx{a, b, c, d};
            std::array<Eigen::Vector3d, 4> v{vectors[a], vectors[b], vectors[c], vectors[d]};
            const PatternShape shape = pattern_shape(v);
            ++result.patterns_tried;
            std::array<int, 5> lo{}, hi{};
            for (std::size_t r = 0; r < 5; ++r) {
              lo[r] = std::clamp(static_cast<int>(std::floor((shape.ratios[r] - tolerance) * bins)),
                                 0, bins - 1);
              hi[r] = std::clamp(static_cast<int>(std::floor((shape.ratios[r] + tolerance) * bins)),
                                 0, bins - 1);
            }
            std::array<int, 5> key{};
            for (key[0] = lo[0]; key[0] <= hi[0]; ++key[0])
              for (key[1] = lo[1]; key[1] <= hi[1]; ++key[1])
                for (key[2] = lo[2]; key[2] <= hi[2]; ++key[2])
                  for (key[3] = lo[3]; key[3] <= hi[3]; ++key[3])
                    for (key[4] = lo[4]; key[4] <= hi[4]; ++key[4]) {
                      for (const DbPattern& p : db.bucket(key)) {
                        bool close = true;
                        for (std::size_t r = 0; r < 5 && close; ++r) {
                          close = std::fabs(p.ratios[r] / 65535.0 - shape.ratios[r]) <= tolerance;
                        }
                        if (!close) continue;
                        // Implied field of view from the largest edge.
                        const double implied_fov = fov_guess *
                                                   static_cast<double>(p.largest_edge_rad) /
                                                   shape.largest_edge_rad;
                        if (implied_fov < fov_lo || implied_fov > fov_hi) continue;
                        if (++result.candidates_verified > options.max_candidates) {
                          result.reason = "search bound reached (" +
                                          std::to_string(options.max_candidates) +
                                          " candidates) without a verified match";
                          result.false_match_probability = best_rejected;
                          return result;
                        }
                        // Correspondence: the permutation whose edges agree best.
                        std::array<Eigen::Vector3d, 4> u;
                        for (std::size_t i = 0; i < 4; ++i) u[i] = db.star_unit(p.stars[i]);
                        double best_cost = 1e300;
                        std::array<int, 4> best_perm{};
                        for (const auto& perm : kPermutations) {
                          double cost = 0.0;
                          for (std::size_t e = 0; e < kPatternEdges; ++e) {
                            const auto i0 = static_cast<std::size_t>(kEdgePairs[e][0]);
                            const auto i1 = static_cast<std::size_t>(kEdgePairs[e][1]);
                            const double db_edge =
                                separation_rad(u[static_cast<std::size_t>(perm[i0])],
                                               u[static_cast<std::size_t>(perm[i1])]);
                            const double diff = shape.edges_rad[e] / shape.largest_edge_rad -
                                                db_edge / static_cast<double>(p.largest_edge_rad);
                            cost += diff * diff;
                          }
                          if (cost < best_cost) {
                            best_cost = cost;
                            best_perm = perm;
                          }
                        }
                        // Focal length from the 6 edges, then the attitude from the 4 stars.
                        PinholeCamera camera = guess;
                        camera.focal_px = guess.focal_px * fov_guess / implied_fov;
                        std::vector<StarMatch> four;
                        for (std::size_t i = 0; i < 4; ++i) {
                          four.push_back({pattern_stars[idx[i]],
                                          p.stars[static_cast<std::size_t>(best_perm[i])]});
                        }
                        Eigen::Matrix3d r;
                        if (!refit(db, stars, four, true, camera, r)) continue;
                        const double fov = camera.fov_rad();
                        if (fov < fov_lo || fov > fov_hi) continue;
                        const double first_radius =
                            std::max(4.0 * options.match_radius_px, 0.01 * size_px);
                        // Cheap screen before the full verification: the other pattern stars
                        // (the brightest of the image) must mostly be catalog stars too.
                        if (!others_match(db, stars, pattern_stars, idx, r, camera, first_radius,
                                          cone)) {
                          continue;
                        }
                        if (++result.full_verifications > options.max_verifications) {
                          result.reason = "search bound reached (" +
                                          std::to_string(options.max_verifications) +
                                          " full verifications) without a verified match";
                          result.false_match_probability = best_rejected;
                          return result;
                        }
                        Verification ver =
                            verify(db, stars, tested, faint, r, camera, true, first_radius,
                                   options.match_radius_px, options.match_radius_px, 4,
                                   sequential_hypotheses(result.candidates_verified, candidate_cap),
                                   cone, predicted);
                        if (!ver.ok) continue;
                        if (ver.false_match_probability <= options.false_match_bound) {
                          result.solved = true;
                          result.sensor_from_icrs = ver.r;
                          result.camera = ver.camera;
                          result.matches = std::move(ver.matches);
                          result.false_match_probability = ver.false_match_probability;
                          result.faint_predicted = ver.faint_predicted;
                          result.faint_matched = ver.faint_matched;
                          return result;
                        }
                        best_rejected = std::min(best_rejected, ver.false_match_probability);
                      }
                    }
          }
  }
  std::ostringstream reason;
  reason << "no candidate verified (" << result.candidates_verified << " candidates from "
         << result.patterns_tried << " image patterns; best false-match probability "
         << best_rejected << " above the bound " << options.false_match_bound << ")";
  result.reason = reason.str();
  result.false_match_probability = best_rejected;
  return result;
}

Identification track(const PatternDatabase& db, std::span<const ImageStar> stars,
                     const PinholeCamera& camera, const Eigen::Matrix3d& predicted_sensor_from_icrs,
                     const TrackOptions& options, std::span<const ImageStar> faint) {
  Identification result;
  result.mode = IdentificationMode::kTracking;
  const std::vector<int> order = by_brightness(stars);
  const std::vector<int> tested(
      order.begin(),
      order.begin() + static_cast<long>(std::min<std::size_t>(
                          order.size(), static_cast<std::size_t>(options.verify_image_stars))));
  if (static_cast<int>(tested.size()) < options.min_matches) {
    result.reason =
        "fewer stars than the tracking minimum of " + std::to_string(options.min_matches);
    return result;
  }
  std::vector<std::uint32_t> cone;
  std::vector<Prediction> predicted;
  Verification ver = verify(db, stars, tested, faint, predicted_sensor_from_icrs, camera, false,
                            options.search_radius_px, options.match_radius_px,
                            options.match_radius_px, 0, 1.0, cone, predicted);
  if (!ver.ok || static_cast<int>(ver.matches.size()) < options.min_matches) {
    result.reason = "too few stars near their predicted positions";
    return result;
  }
  result.false_match_probability = ver.false_match_probability;
  if (ver.false_match_probability > options.false_match_bound) {
    std::ostringstream reason;
    reason << "tracking match not significant (false-match probability "
           << ver.false_match_probability << ")";
    result.reason = reason.str();
    return result;
  }
  result.solved = true;
  result.sensor_from_icrs = ver.r;
  result.camera = ver.camera;
  result.matches = std::move(ver.matches);
  result.faint_predicted = ver.faint_predicted;
  result.faint_matched = ver.faint_matched;
  return result;
}

Eigen::Matrix3d propagate_attitude(const Eigen::Matrix3d& sensor_from_icrs,
                                   const Eigen::Vector3d& body_rate_rad_s, double dt_s) {
  const Eigen::Vector3d angle = body_rate_rad_s * dt_s;
  if (angle.norm() == 0.0) return sensor_from_icrs;
  return Eigen::AngleAxisd(-angle.norm(), angle.normalized()).toRotationMatrix() * sensor_from_icrs;
}

attitude::AttitudeSolution solve_identified_attitude(const PatternDatabase& db,
                                                     std::span<const ImageStar> stars,
                                                     const Identification& identification,
                                                     double centroid_sigma_px,
                                                     const attitude::ApparentDirections* apparent) {
  std::vector<attitude::VectorObservation> obs;
  obs.reserve(identification.matches.size());
  const double sigma_rad = centroid_sigma_px / identification.camera.focal_px;
  for (const auto& m : identification.matches) {
    const ImageStar& s = stars[static_cast<std::size_t>(m.image_index)];
    const Eigen::Vector3d reference = apparent != nullptr
                                          ? apparent->apparent(db.star_astrometry(m.db_star))
                                          : db.star_unit(m.db_star);
    obs.push_back({identification.camera.direction(s.x_px, s.y_px), reference, sigma_rad});
  }
  return attitude::solve_wahba(obs);
}

}  // namespace startrack::ident
