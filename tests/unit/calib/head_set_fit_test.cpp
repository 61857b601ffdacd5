// core/calib/head_set_fit: the joint calibration of two heads on one base from simultaneous
// frames. Synthetic stars (no pixels: the true model's exact pixel plus Gaussian centroid
// noise of a known sigma), two heads of a 2 deg, 1024^2 sensor 90 deg apart, each with its
// own lens errors and a misalignment of arcminutes. The bounds come from the noise: with the
// sigma given exactly the joint chi-square per degree of freedom is 1 within a few
// sqrt(2 / dof); the recovered alignment is a draw from the fit's covariance (4 sigma, 6e-5
// two-sided per axis) and well under the noise of a single frame. The rendered figures are
// bench/calib/head_set_calibration's.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "core/astro/site.hpp"
#include "core/attitude/mounting.hpp"
#include "core/calib/head_set_fit.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::calib {
namespace {

constexpr double kSigmaPx = 0.1;

NominalGeometry geometry() {
  NominalGeometry g;
  g.width_px = 1024;
  g.height_px = 1024;
  g.focal_length_px = 512.0 / std::tan(deg_to_rad(1.0));
  return g;
}

Eigen::Matrix3d small_rotation(double x_arcsec, double y_arcsec, double z_arcsec) {
  const Eigen::Vector3d v(arcsec_to_rad(x_arcsec), arcsec_to_rad(y_arcsec),
                          arcsec_to_rad(z_arcsec));
  return Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
}

Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

struct TrueHead {
  std::string id;
  Eigen::Matrix3d nominal;
  Eigen::Matrix3d base_from_head;  // nominal x misalignment
  SensorModel model;
};

std::vector<TrueHead> true_heads() {
  const NominalGeometry g = geometry();
  const double f = g.focal_length_px;
  frames::MountingAngles side;
  side.boresight_elevation_rad = 0.0;  // at the horizon: 90 deg from the zenith head
  side.boresight_azimuth_rad = deg_to_rad(90.0);
  const Eigen::Matrix3d nominal_b = frames::base_from_head_of(side, "test");
  return {
      {"A", Eigen::Matrix3d::Identity(), small_rotation(60.0, -40.0, 90.0),
       SensorModel(SensorModelType::kPhysical, g,
                   {f * 1.0008, f * 1.0009, 515.3, 508.1, 2.0, 0, 0, 2e-5, -3e-5, 0, 0, 0})},
      {"B", nominal_b, nominal_b * small_rotation(-150.0, 100.0, 200.0),
       SensorModel(SensorModelType::kPhysical, g,
                   {f * 0.9995, f * 0.9994, 508.4, 514.0, -1.5, 0, 0, -1e-5, 2e-5, 0, 0, 0})},
  };
}

// One head's frame: `stars` random directions in its field, their reference direction
// (reference_from_base applied to the base direction) and the noisy true pixel.
CalibrationFrame frame_of(const TrueHead& head, const Eigen::Matrix3d& reference_from_base,
                          std::mt19937_64& rng, int stars, const std::string& name) {
  std::uniform_real_distribution<double> u(20.0, 1003.0);
  std::normal_distribution<double> noise(0.0, kSigmaPx);
  CalibrationFrame frame;
  frame.name = name;
  for (int i = 0; i < stars; ++i) {
    const PixelPoint p{u(rng), u(rng)};
    const Eigen::Vector3d head_dir = *head.model.pixel_to_base_direction(p);
    MatchedStar s;
    s.catalog_id = static_cast<std::uint32_t>(i + 1);
    s.x_px = p.x_px + noise(rng);
    s.y_px = p.y_px + noise(rng);
    s.sigma_px = kSigmaPx;
    s.reference_unit = (reference_from_base * head.base_from_head * head_dir).normalized();
    frame.stars.push_back(s);
  }
  return frame;
}

std::vector<HeadSetHead> inputs(const std::vector<TrueHead>& truth) {
  std::vector<HeadSetHead> in;
  for (const TrueHead& t : truth) {
    HeadSetHead h;
    h.id = t.id;
    h.nominal_base_from_head = t.nominal;
    h.initial = SensorModel::nominal(SensorModelType::kPhysical, geometry());
    in.push_back(h);
  }
  return in;
}

Eigen::Matrix3d true_relative(const std::vector<TrueHead>& t) {
  return centre_ray_frame(t[0].model, t[0].base_from_head).transpose() *
         centre_ray_frame(t[1].model, t[1].base_from_head);
}

TEST(HeadSetFit, OpticalRecoversTheRelativeAlignmentWithinItsCovariance) {
  const std::vector<TrueHead> truth = true_heads();
  std::vector<HeadSetHead> in = inputs(truth);
  std::mt19937_64 rng(7);
  for (int k = 0; k < 40; ++k) {
    const Eigen::Matrix3d icrs_from_base = random_rotation(rng);  // one instant, both heads
    for (std::size_t h = 0; h < truth.size(); ++h) {
      CalibrationFrame f =
          frame_of(truth[h], icrs_from_base, rng, 30, "epoch " + std::to_string(k));
      f.reference_frame = ReferenceFrame::kGcrsApparent;
      in[h].frames.push_back(f);
    }
  }
  HeadSetRunOptions options;
  options.set.fit.mode = CalibrationMode::kOptical;
  options.holdout_every = 5;
  const HeadSetRun run = run_head_set_calibration(in, options);
  const HeadSetFit& fit = run.fit;
  ASSERT_TRUE(fit.covariance_ok);
  EXPECT_EQ(run.held_out.size(), 8u);
  EXPECT_EQ(run.per_head.size(), 2u);
  // chi2 / dof = 1 +- 4 sqrt(2 / dof) (dof ~ 3800): the lens and the alignment are modelled.
  const double reduced = fit.chi_square / fit.degrees_of_freedom;
  EXPECT_NEAR(reduced, 1.0, 4.0 * std::sqrt(2.0 / fit.degrees_of_freedom)) << reduced;
  EXPECT_NEAR(fit.rms_px, kSigmaPx, 0.01);
  EXPECT_EQ(fit.heads[0].correction_rad, Eigen::Vector3d::Zero());  // the gauge: A held

  const Eigen::Vector3d e =
      alignment_error_rad(relative_alignment(fit, 0, 1), true_relative(truth));
  const Eigen::Vector3d s = relative_alignment_covariance(fit, 0, 1).diagonal().cwiseSqrt();
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(std::fabs(e[i]), 4.0 * s[i]) << "axis " << i << ": " << rad_to_arcsec(e[i]) << "\"";
  }
  // The weak direction is a rotation about a head's own boresight (a small field's roll):
  // sigma = (sigma_px / f) / r_rms / sqrt(stars of the head), r_rms = sqrt(2/3) x 1 deg for
  // stars uniform over the square field; the other axes are tilts, far better.
  const double stars_a = 30.0 * static_cast<double>(run.fitted.size());
  const double roll_sigma = kSigmaPx / geometry().focal_length_px /
                            (std::sqrt(2.0 / 3.0) * deg_to_rad(1.0)) / std::sqrt(stars_a);
  EXPECT_GT(s.maxCoeff(), 0.6 * roll_sigma);
  EXPECT_LT(s.maxCoeff(), 1.6 * roll_sigma);
  EXPECT_LT(s.minCoeff(), 0.1 * roll_sigma);
  // The nominal installation was arcminutes off: the correction found them.
  const Eigen::Vector3d nominal_e = alignment_error_rad(
      centre_ray_frame(in[0].initial, in[0].nominal_base_from_head).transpose() *
          centre_ray_frame(in[1].initial, in[1].nominal_base_from_head),
      true_relative(truth));
  EXPECT_GT(rad_to_arcsec(nominal_e.norm()), 60.0);
  // Lenses: the focal length within 4 sigma, the held-out residuals at the noise (0.7"/px x
  // 0.1 px per axis, Table 1's total ~ sqrt(2) x that; 30 % for the sampling and the fit).
  for (std::size_t h = 0; h < 2; ++h) {
    const double dfx = fit.heads[h].model.params()[0] - truth[h].model.params()[0];
    EXPECT_LE(std::fabs(dfx), 4.0 * std::sqrt(fit.heads[h].covariance(0, 0))) << h;
    ASSERT_TRUE(run.out_of_sample[h].has_value());
    const double star_sigma = rad_to_arcsec(kSigmaPx / geometry().focal_length_px);
    EXPECT_LT(run.out_of_sample[h]->total_true_rms_arcsec, 1.3 * std::sqrt(2.0) * star_sigma);
  }
  // One record for the set, its id from its content.
  const nlohmann::json record = head_set_record_json(run, {}, "test");
  EXPECT_EQ(record["heads"].size(), 2u);
  EXPECT_EQ(record["id"], calibration_content_id(record));
  EXPECT_EQ(record["relative_alignment"][0]["head"], "B");
  // Read back as a whole: every head's model and installation, or nothing.
  const HeadSetRecord back = head_set_record_from_json(record, "test record");
  ASSERT_EQ(back.heads.size(), 2u);
  EXPECT_EQ(back.reference_head, "A");
  EXPECT_LT((back.heads[1].base_from_head - fit.heads[1].base_from_head).norm(), 1e-12);
  EXPECT_EQ(back.heads[1].model.params()[0], fit.heads[1].model.params()[0]);
  nlohmann::json edited = record;
  edited["heads"][1]["params"]["k1"] = 0.0;  // one head changed: the whole set is refused
  EXPECT_THROW(head_set_record_from_json(edited, "edited"), InputError);
  nlohmann::json skewed = record;
  skewed["heads"][0]["base_from_head"][0][0] = 1.01;
  skewed["id"] = calibration_content_id(skewed);
  try {
    head_set_record_from_json(skewed, "skewed");
    FAIL() << "no throw";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("head A: base_from_head is not a proper rotation"),
              std::string::npos)
        << error.what();
  }
}

TEST(HeadSetFit, LeadingRecoversEveryHeadsInstallationOnTheBase) {
  const std::vector<TrueHead> truth = true_heads();
  std::vector<HeadSetHead> in = inputs(truth);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> tilt(0.0, deg_to_rad(3.0));
  for (int k = 0; k < 30; ++k) {
    // A per-epoch base attitude (a rolling base), known: ned_from_base.
    const Eigen::Matrix3d ned_from_base =
        (Eigen::AngleAxisd(tilt(rng), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(tilt(rng), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(deg_to_rad(12.0 * k), Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    for (std::size_t h = 0; h < truth.size(); ++h) {
      CalibrationFrame probe;
      probe.reference_frame = ReferenceFrame::kObservedEnu;
      probe.ned_from_base = ned_from_base;
      const Eigen::Matrix3d enu_from_base = base_from_enu(probe).transpose();
      CalibrationFrame f = frame_of(truth[h], enu_from_base, rng, 30, "epoch " + std::to_string(k));
      f.reference_frame = ReferenceFrame::kObservedEnu;
      f.ned_from_base = ned_from_base;
      f.site = astro::make_site_deg(121.3944, 38.5222, 50.0, "test");
      f.local_era_rad = 0.3 * k;
      in[h].frames.push_back(f);
    }
  }
  HeadSetRunOptions options;
  options.set.fit.mode = CalibrationMode::kLeading;
  const HeadSetRun run = run_head_set_calibration(in, options);
  const HeadSetFit& fit = run.fit;
  ASSERT_TRUE(fit.covariance_ok);
  const double reduced = fit.chi_square / fit.degrees_of_freedom;
  EXPECT_NEAR(reduced, 1.0, 4.0 * std::sqrt(2.0 / fit.degrees_of_freedom)) << reduced;
  for (std::size_t h = 0; h < 2; ++h) {
    // Each head's centre-ray frame on the base against the truth, in its own centre-ray
    // axes, with the covariance of its correction turned into them.
    const Eigen::Matrix3d est = centre_ray_frame(fit.heads[h].model, fit.heads[h].base_from_head);
    const Eigen::Matrix3d tru = centre_ray_frame(truth[h].model, truth[h].base_from_head);
    const Eigen::Vector3d e = alignment_error_rad(est, tru);
    const Eigen::Matrix3d q = fit.heads[h].base_from_head.transpose() * est;  // head_from_centre
    const Eigen::Matrix3d c =
        q.transpose() *
        fit.correction_covariance.block<3, 3>(3 * static_cast<long>(h), 3 * static_cast<long>(h)) *
        q;
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(std::fabs(e[i]), 4.0 * std::sqrt(c(i, i)) + arcsec_to_rad(1e-3))
          << fit.heads[h].id << " axis " << i << ": " << rad_to_arcsec(e[i]) << "\"";
    }
    // As above: the weak axis is the roll about the head's boresight, the tilts far better.
    const double stars = 30.0 * 30.0;
    const double roll_sigma = kSigmaPx / geometry().focal_length_px /
                              (std::sqrt(2.0 / 3.0) * deg_to_rad(1.0)) / std::sqrt(stars);
    const Eigen::Vector3d s = c.diagonal().cwiseSqrt();
    EXPECT_GT(s.maxCoeff(), 0.6 * roll_sigma) << fit.heads[h].id;
    EXPECT_LT(s.maxCoeff(), 1.6 * roll_sigma) << fit.heads[h].id;
    EXPECT_LT(s.minCoeff(), 0.1 * roll_sigma) << fit.heads[h].id;
  }
}

// The daemon applies a head's set calibration as one model at the head's NOMINAL mounting:
// nominal * folded(pixel) must be base_from_head * model(pixel) over the whole detector (to
// rounding: the fold is exact, 1e-12 rad is far below any fitted quantity), and a model
// already carrying a rotation keeps it under the correction.
TEST(HeadSetFit, ModelWithMountingCarriesTheCorrectionInTheModelsRotation) {
  const std::vector<TrueHead> truth = true_heads();
  for (const TrueHead& t : truth) {
    std::vector<double> p(t.model.params().begin(), t.model.params().end());
    p[9] = arcsec_to_rad(30.0);  // an installation already in the model's rotation
    p[11] = arcsec_to_rad(-45.0);
    const SensorModel model(SensorModelType::kPhysical, geometry(), p);
    const SensorModel folded = model_with_mounting(model, t.nominal, t.base_from_head);
    for (const double x : {10.0, 300.0, 512.0, 1013.0}) {
      for (const double y : {10.0, 700.0, 1013.0}) {
        const Eigen::Vector3d want = t.base_from_head * *model.pixel_to_base_direction({x, y});
        const Eigen::Vector3d got = t.nominal * *folded.pixel_to_base_direction({x, y});
        EXPECT_LT((got - want).norm(), 1e-12) << t.id << " pixel " << x << ", " << y;
      }
    }
    for (std::size_t k = 0; k < 9; ++k) EXPECT_EQ(folded.params()[k], model.params()[k]);
  }
  EXPECT_THROW(model_with_mounting(truth[0].model, Eigen::Matrix3d::Identity(),
                                   -Eigen::Matrix3d::Identity()),
               InputError);
}

TEST(HeadSetFit, BadInputIsNamed) {
  const std::vector<TrueHead> truth = true_heads();
  std::vector<HeadSetHead> in = inputs(truth);
  std::mt19937_64 rng(3);
  in[0].frames.push_back(frame_of(truth[0], Eigen::Matrix3d::Identity(), rng, 10, "e0"));
  HeadSetOptions options;
  options.fit.mode = CalibrationMode::kOptical;
  try {
    fit_head_set(in, options);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("head B has 0 frames"), std::string::npos) << e.what();
  }
  options.reference_head = 5;
  EXPECT_THROW(fit_head_set(in, options), InputError);
}

}  // namespace
}  // namespace startrack::calib
