#pragma once
// Level and noise of integer pixel values whose noise is comparable to the quantisation step
// (8-bit short exposures: read noise ~1 ADU, background near 0, so the lower tail clips at 0).
//
// There the order-statistic and clipped-moment estimates of background.cpp fail: quantiles
// are whole ADU (a 1-ADU noise can read 0, 0.5, 1 or 2 from "median - 15.87 % quantile"),
// clipping at whole values cuts the distribution at the wrong place, and values clipped at 0
// pull the moments down. Instead the histogram is fitted by maximum likelihood with the model
// of the samples: value = clamp(round(level + sigma z), 0, ...), z ~ N(0, 1): bin k holds
// Phi((k + 0.5 - level) / sigma) - Phi((k - 0.5 - level) / sigma), the bin at the floor value
// everything below k + 0.5. Only bins up to level + 2.5 sigma take part (the likelihood is
// truncated to them), so stars and hot pixels in the upper tail do not count.

#include <cstdint>
#include <optional>
#include <span>

namespace startrack::image {

struct QuantisedNormal {
  double level_adu = 0.0;  // mean of the underlying (continuous) normal
  double sigma_adu = 0.0;  // its standard deviation, without the quantisation
  // The scatter of the pixel values about the level: sqrt(sigma^2 + 1/12) (the quantisation
  // adds a uniform step of variance 1/12 ADU^2 for sigma >~ 0.4 ADU): the noise a detection
  // threshold and a flux error must use.
  double pixel_noise_adu() const;
};

// `counts[i]` = number of samples of value `first_value + i`; `floor_value` is the smallest
// value the ADC can give (samples there are "at or below"). `level_guess`, `sigma_guess`
// start the search (e.g. the median and median - 15.87 % quantile; sigma_guess may be 0).
// nullopt when fewer than 16 samples lie in the fitted range or the fit does not converge.
std::optional<QuantisedNormal> fit_quantised_normal(std::span<const std::uint32_t> counts,
                                                    long first_value, long floor_value,
                                                    double level_guess, double sigma_guess);

}  // namespace startrack::image
