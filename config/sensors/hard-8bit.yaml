# The hard class of issue 18: a short-exposure 8-bit camera (1392 x 1040, ICX285-like 6.45 um
# pixels, 15.7"/px, 6.07 deg across), read noise ~1 ADU (quantised), background near 0
# (bias 1 ADU: ~16 % of the sky pixels clip at 0), thousands of hot pixels and impulse-noise
# spikes of 5-40 ADU, and only ~8-12 stars above SNR 7 per field.
# Measured over the 200 pointings of `ident_report --frames-from render --config hard`
# (2026-12-22): the truth's best achievable SNR (PSF-weighted, docs/image-and-extraction.md)
# reaches 7 at V 7.46 and 5 at V 7.88; stars above SNR 7 per frame by that bound: median 16
# (5-95 %: 7-30, min 4); at SNR >= 7 as the extractor measures it (its SNR is 0.6-0.8 x the
# bound here): median 9 (4-19). So the set is the issue's class by what a frame shows, not
# harsher than it: no change to the zero point, PSF or exposure.
# Rendered and solved by `ident_report --frames-from render --config hard`.
name: hard-8bit
detector:
  width_px: 1392
  height_px: 1040
  pixel_pitch_um: 6.45
  bit_depth: 8
  gain_e_per_adu: 6.0          # 8-bit ADC: 1530 e- at 255 ADU
  read_noise_e: 6.0            # 1.0 ADU (1.04 ADU with the quantisation)
  dark_current_e_per_s: 0.0
  full_well_e: 18000
  bias_adu: 1.0                # background near 0
  psf_sigma_px: 0.9
  hot_pixel_fraction: 2.0e-3   # 2895 hot pixels
  hot_pixel_current_e_per_s: 600          # 5 ADU in 50 ms ...
  hot_pixel_current_max_e_per_s: 4800     # ... to 40 ADU, log-uniform
  hot_pixel_seed: 18
  spike_pixel_fraction: 1.0e-3 # 1448 impulse-noise spikes per frame, 5-40 ADU
  spike_min_e: 30
  spike_max_e: 240
optics:
  fov_deg: 6.07
  zero_point_e_per_s: 3.2e6    # V 7: 254 e- in 50 ms, bound SNR 9.9 (extractor ~6-7)
  magnitude_limit: 8.5         # fainter stars rendered too (below the detection limit)
sky:
  mag_per_arcsec2: 21.0
exposure_s: 0.05
