# startrackd configuration: the example and the defaults (reference: docs/operations.md).
#
# Every key of the daemon is shown with its DEFAULT value, except sensor_model, site and
# source, which have none. Units are in the key names (_s seconds, _px pixels, _deg degrees,
# _arcsec arcseconds, _hpa hectopascal, _c Celsius, _um micrometres). Unknown keys are errors
# (a typo never passes silently); only source.<type> belongs to the frame-source plugin.
# Relative paths resolve against the folder of this file.
#
# This example runs the simulator ('sim' source) with the 10 deg sensor of
# config/sensors/wide-10deg.yaml on a ship at the seed paper's site (E 121.394444,
# N 38.522222, 50 m). Check it without starting: startrackd --check-config --config FILE

# Identity of this sensor on the DDS network (the key of every topic): [A-Za-z0-9_-]{1,32}.
sensor_id: startrack

# trace | debug | info | warn | error. Logs go to stderr (the journal under systemd).
log_level: info

# Catalog, pattern database and calibrations. The unit file's StateDirectory= creates it.
# `startrackd --state-dir DIR` overrides it (and what defaults to a path inside it).
state_dir: /var/lib/startrack
# Defaults inside the state directory (give them to put the files elsewhere):
# catalog: <state_dir>/catalog.stcat      # star catalog (`startrack catalog build`)
# database: <state_dir>/patterns.stpdb    # pattern database (`startrack db build`)

dds:
  domain_id: 0        # 0..230; the network itself is CYCLONEDDS_URI's (deploy/cyclonedds.xml)
  # DDS Security (docs/operations.md): the daemon's identity, as deploy/security/make-security.sh
  # makes it. Without it the daemon runs UNSECURED (a lab) and warns at start.
  # security_file: /etc/startrack/security/identities/startrackd-startrack/security.yaml

# The sensor model until a calibration is applied (required; at start-up
# <calibration.dir>/current.json, when present, takes precedence over a model by type). Either
#   sensor_model: {calibration_file: /var/lib/startrack/calibrations/current.json}
# (a calibration written by `startrack calibrate` or the calibration manager), or a model type
# with its nominal geometry and parameters (core/calib/sensor_models.hpp):
sensor_model:
  type: physical      # physical | poly14 | affine6
  width_px: 1024      # detector columns
  height_px: 1024     # detector rows
  fov_deg: 10.0       # field of view across the width; or focal_px: nominal focal length, px
  # cx_px: 511.5      # boresight pixel (principal point); default the detector centre
  # cy_px: 511.5
  # Parameters by name (core/calib/sensor_models.hpp); an angle *_rad is given in radians, or
  # in arcsec as *_arcsec (not both);
  # unnamed ones keep their nominal (perfect-sensor) value; {} = the nominal model. Here: the
  # simulated sensor's true model (true_model of sensors/wide-10deg.yaml), so the attitude is
  # valid from the first frame. With {} about half the frames come out DEGRADED (the lens
  # distortion is not modelled) until a remote calibration fixes it.
  params: {k1: -0.05, p1: 1.0e-5, rx_arcsec: 60.0, ry_arcsec: 30.0, rz_arcsec: -90.0}

# The head's nominal mounting on the base (optional; default the boresight at the base's
# zenith). The solver turns the model's head directions into the base frame by it; a leading
# calibration fits the installation error on top of it, bootstraps it from the frames and
# reports a configured mounting the frames contradict by more than 1 deg (docs/calibration.md).
# mounting:
#   boresight_elevation_deg: 60   # above the deck plane; 90 = zenith
#   boresight_azimuth_deg: 135    # from the bow through starboard
#   rotation_deg: 37              # about the boresight, right-handed about head +z
# or  mounting: {base_from_head: [[r11, r12, r13], [r21, r22, r23], [r31, r32, r33]]}

# A static site: enables yaw/pitch/roll to local level (optional; default none).
site: &site
  lon_deg: 121.394444  # east positive
  lat_deg: 38.522222   # geodetic (WGS84)
  height_m: 50.0       # above the ellipsoid

# A moving ship's position from the navigation system on DDS (topic startrack/ShipPosition),
# aged by its own time stamp against this host's clock: used while younger than max_age_s,
# else the static site above serves; one stamped more than max_future_s ahead is refused.
position:
  from_dds: false
  max_age_s: 5.0
  max_future_s: 1.0

time:
  dut1_s: 0.0          # UT1 - UTC, s, |dut1_s| < 0.9
  # iers_file: finals2000A.all   # IERS table: UT1 - UTC and polar motion per frame instead

# Refraction (pressure_hpa 0 = off). Used when the site is known: yaw/pitch/roll are solved
# against the stars' observed places (diurnal aberration, refraction from this weather).
weather:
  pressure_hpa: 0.0
  temperature_c: 10.0
  relative_humidity: 0.5   # 0..1
  wavelength_um: 0.55

pipeline:
  workers: 0               # solver threads, 0..64; 0 = one per core
  queue_capacity: 4        # frames waiting for a worker, 1..1024; a full queue drops (counted)
  max_frame_age_s: 2.0     # a frame older than this when a worker takes it is dropped as stale
  tracking: true           # track from the previous solution before lost-in-space

# The frame solver; the defaults are `startrack solve`'s.
solver:
  fov_deg: 0.0             # FOV estimate across the larger dimension; 0 = from the sensor model
  fov_tolerance: 0.1       # relative tolerance of that estimate
  match_radius_px: 3.0     # largest star-to-prediction distance
  false_match_bound: 1.0e-9  # accept an identification only below this false-match probability
  max_stars: 60            # brightest point sources used
  min_snr: 5.0             # detections below this signal-to-noise ratio are dropped
  max_fwhm_ratio: 2.5      # detections wider than this times the median FWHM are dropped
  min_psf_chi2: 0          # drop detections a single hot pixel fits about as well as the PSF (-1000 = off)
  pattern_stars: 12        # brightest image stars combined into patterns, 4..40
  max_verifications: 300   # bound on verifications per frame (bounds unsolvable frames' time)
  centroid_sigma_px: 0.0   # centroid noise per axis; 0 = the extractor's estimate
  gain_e_per_adu: 0.0      # detector gain, e-/ADU: honest photon-noise centroid errors; 0 = unknown
  degraded_residual_ratio: 3.0  # status DEGRADED when residual RMS > this x the stated noise

# Remote calibration (CalibrationRequest on DDS): limits and acceptance.
calibration:
  # dir: <state_dir>/calibrations   # where calibrations are written (default)
  max_frames: 500          # largest frame count a request may ask for
  max_duration_s: 3600.0   # longest collection a request may ask for
  min_frames: 4            # fewer collected frames: the request fails; >= holdout_every
  holdout_every: 4         # every k-th collected frame is held out for validation
  accept_max_rms_out_of_sample_arcsec: 5.0  # the new model's out-of-sample RMS must be below
  accept_max_rms_ratio: 1.0  # ... and below this times the old model's on the same frames
  accept_max_installation_change_arcsec: 3600.0  # largest change of the mounting rotation
                                                 # from the commissioned (configured) model
  max_requests_per_minute: 10  # flood limit, per requester and on accepted requests
  allow_request_overrides: false  # leading mode: a request's own site/weather/dut1 refused
  max_collection_s: 900.0  # wall-clock bound of any collection, s

health:
  period_s: 1.0            # SensorHealth publication period

systemd:
  watchdog: true           # ping the watchdog when the unit sets WatchdogSec=

pixel_correction:          # before extraction (docs/operations.md, "pixel_correction")
  # dark_frame: dark.fits   # subtracted from every frame (FITS, PNG, TIFF or PGM; the frames'
                            # size, and their bit depth unless float)
  # flat_frame: flat.fits   # every frame divided by it, normalised to its median (all > 0)
  fixed_pattern:           # hot pixels learned from the frames themselves
    learn: false           # learn and apply the map (SensorHealth.fixed_pattern_pixels)
    # file: defaults to <state_dir>/fixed_pattern.stfpm
    learn_every_frames: 10 # feed one frame in this many ...
    min_motion_px: 3.0     # ... once the sky moved this far since the last one fed
    time_constant_frames: 16  # a hot pixel is flagged after ~11 fed frames
    threshold_sigma: 4.0   # bright: above the 4-neighbour mean by this many sigma ...
    min_excess_adu: 2.0    # ... and by at least this
    save_period_s: 60.0    # written to the state directory this often, and at stop

ros2:                      # ROS 2 on the wire, no ROS needed here (docs/ros2.md)
  enabled: false           # sensor_msgs/Imu on rt<namespace>/imu, DiagnosticArray on rt/diagnostics
  namespace: /startrack    # ROS 2 namespace of the Imu topic
  frame_id: startrack_base # header.frame_id: the base in FLU

source:
  type: sim                # a plugin of plugins/registry.cpp: sim | replay | aravis;
                           # only the chosen type's section is needed
  # The plugin's own section (keys: the plugin's documentation).
  sim:
    sensor_file: sensors/wide-10deg.yaml  # the TRUE sensor (relative to this folder)
    # catalog: defaults to <state_dir>/catalog.stcat; or synthetic_sky: true
    frame_rate_hz: 2.0
    start_time: now        # or an ISO 8601 UTC time
    frames: 0              # 0 = unlimited
    seed: 1
    dut1_s: 0.0
    # A ship rolling and pitching at the site. For leading building (a leveled,
    # north-aligned base) use: motion: {profile: leading}
    motion:
      profile: ship
      heading_deg: 30.0
      heading_rate_deg_s: 0.0
      roll_amplitude_deg: 5.0
      roll_period_s: 10.0
      pitch_amplitude_deg: 2.0
      pitch_period_s: 8.0
      yaw_amplitude_deg: 1.0
      yaw_period_s: 60.0
    site: *site
    weather: {pressure_hpa: 0.0, temperature_c: 10.0, relative_humidity: 0.5,
              wavelength_um: 0.55}
    # truth_file: /tmp/startrack-truth.jsonl   # simulator truth per frame, JSON lines

# Several camera heads on one base (docs/operations.md, "heads"): instead of the top-level
# sensor_model and source, a list of heads, each its own id, sensor_model, source and
# mounting; the fused attitude is then the sensor's main output (Attitude head "").
# heads:
#   - id: zenith
#     sensor_model: {calibration_file: /var/lib/startrack/zenith-cal.json}
#     source: {type: aravis, aravis: {address: 192.168.10.21}}
#   - id: side
#     sensor_model: {calibration_file: /var/lib/startrack/side-cal.json}
#     source: {type: aravis, aravis: {address: 192.168.10.22}}
#     mounting: {boresight_elevation_deg: 45.0, boresight_azimuth_deg: 90.0, rotation_deg: 0.0}
# fusion: {max_age_s: 0.5}
