#include "core/ident/point_sources.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace startrack::ident {

namespace {
// SNR weight cap of the width mode: a saturated star's bloated width weighs no more than an
// SNR-100 star's.
constexpr double kCompactMaxWeightSnr = 100.0;
}  // namespace

double compact_fwhm_px(const std::vector<Detection>& detections, double min_snr) {
  std::vector<std::pair<double, double>> logs;  // ln FWHM, weight
  for (const auto& d : detections) {
    if (d.fwhm_px > 0.0 && d.snr >= min_snr) {
      logs.emplace_back(std::log(d.fwhm_px), std::min(d.snr, kCompactMaxWeightSnr));
    }
  }
  if (logs.size() < 10) return 0.0;
  std::sort(logs.begin(), logs.end());
  constexpr double kBin = 0.1;
  const double lo = logs.front().first;
  const std::size_t bins = static_cast<std::size_t>((logs.back().first - lo) / kBin) + 1;
  std::vector<double> weight(bins + 2, 0.0);
  for (const auto& [l, w] : logs) weight[static_cast<std::size_t>((l - lo) / kBin) + 1] += w;
  std::size_t best = 1;
  double best_weight = -1.0;
  for (std::size_t b = 1; b <= bins; ++b) {
    const double smoothed = weight[b - 1] + weight[b] + weight[b + 1];
    if (smoothed > best_weight) {
      best_weight = smoothed;
      best = b;
    }
  }
  return std::exp(lo + (static_cast<double>(best) - 0.5) * kBin);
}

PointSources select_point_sources(const std::vector<Detection>& detections,
                                  const PointSourceOptions& options) {
  double reference_px = options.reference_fwhm_px;
  if (!(reference_px > 0.0)) {
    std::vector<double> widths;
    for (const auto& d : detections) {
      if (d.fwhm_px > 0.0) widths.push_back(d.fwhm_px);
    }
    std::sort(widths.begin(), widths.end());
    reference_px = widths.empty() ? 0.0 : widths[widths.size() / 2];
  }
  const double max_fwhm_px =
      reference_px > 0.0 ? options.max_fwhm_ratio * std::max(1.0, reference_px) : 1e300;
  PointSources out;
  const bool shape_test = options.min_psf_chi2 > -std::numeric_limits<double>::infinity();
  std::vector<int> doubtful;
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    if (d.fwhm_px > max_fwhm_px) {
      ++out.rejected_wide;
      continue;
    }
    if (d.snr < options.min_snr) {
      ++out.rejected_faint;
      if (d.psf_over_pixel_chi2 >= options.min_psf_chi2) {
        out.faint.push_back({d.x_px, d.y_px, d.flux});
        out.faint_detection_index.push_back(static_cast<int>(i));
      }
      continue;
    }
    if (d.psf_over_pixel_chi2 < options.min_psf_chi2) {
      ++out.rejected_sharp;
      continue;
    }
    if (shape_test && d.psf_over_pixel_chi2 < kConfidentPsfChi2) {
      doubtful.push_back(static_cast<int>(i));
      continue;
    }
    // Past the cut the scan goes on for the faint detections only.
    if (static_cast<int>(out.stars.size()) >= options.max_stars) continue;
    out.stars.push_back({d.x_px, d.y_px, d.flux});
    out.detection_index.push_back(static_cast<int>(i));
  }
  for (const int i : doubtful) {
    if (static_cast<int>(out.stars.size()) >= options.max_stars) break;
    const Detection& d = detections[static_cast<std::size_t>(i)];
    out.stars.push_back({d.x_px, d.y_px, d.flux * kDoubtfulFluxWeight});
    out.detection_index.push_back(i);
  }
  return out;
}

PointSourceIdentification identify_point_sources(const PatternDatabase& db,
                                                 const std::vector<Detection>& detections,
                                                 int width_px, int height_px,
                                                 const PointSourceOptions& points,
                                                 const IdentifyOptions& identify) {
  PointSourceIdentification out;
  out.points = select_point_sources(detections, points);
  if (out.points.stars.empty()) {
    out.identification.reason = "no point sources among the detections";
    return out;
  }
  out.identification =
      identify_lost_in_space(db, out.points.stars, width_px, height_px, identify, out.points.faint);
  out.compact_fwhm_px = compact_fwhm_px(detections, points.min_snr);
  if (out.identification.solved || !(out.compact_fwhm_px > 0.0)) return out;
  PointSourceOptions tight = points;
  tight.reference_fwhm_px = out.compact_fwhm_px;
  tight.max_fwhm_ratio = kCompactFwhmRatio;
  PointSources compact = select_point_sources(detections, tight);
  if (compact.stars.size() < 4 || compact.detection_index == out.points.detection_index) return out;
  IdentifyOptions half = identify;
  half.max_verifications = std::max(1, identify.max_verifications / 2);
  half.max_candidates = std::max(1, identify.max_candidates / 2);
  Identification retry =
      identify_lost_in_space(db, compact.stars, width_px, height_px, half, compact.faint);
  if (retry.solved) {
    out.identification = std::move(retry);
    out.points = std::move(compact);
    out.compact_retry = true;
  }
  return out;
}

}  // namespace startrack::ident
