#include "core/calib/multi_frame_fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <type_traits>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "core/attitude/frames.hpp"
#include "core/attitude/mounting.hpp"
#include "core/attitude/wahba.hpp"
#include "core/calib/single_frame_fit.hpp"
#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::calib {

const char* to_string(CalibrationMode mode) {
  return mode == CalibrationMode::kOptical ? "optical" : "leading";
}

CalibrationMode calibration_mode_from_string(const std::string& text, const std::string& source) {
  if (text == "optical") return CalibrationMode::kOptical;
  if (text == "leading") return CalibrationMode::kLeading;
  throw_bad_value("calibration mode", '"' + text + '"', source, "is not optical or leading");
}

std::vector<std::string> default_fixed_params(CalibrationMode mode, SensorModelType type) {
  if (type != SensorModelType::kPhysical) return {};
  if (mode == CalibrationMode::kOptical) {
    return {"cx_px", "cy_px", "k3", "rx_rad", "ry_rad", "rz_rad"};
  }
  return {"cx_px", "cy_px", "k3"};
}

Eigen::Matrix3d solve_frame_attitude(const CalibrationFrame& frame, const SensorModel& model) {
  std::vector<attitude::VectorObservation> obs;
  for (const MatchedStar& s : frame.stars) {
    const auto body = model.pixel_to_base_direction({s.x_px, s.y_px});
    if (!body) continue;
    obs.push_back({*body, s.reference_unit, s.sigma_px / model.geometry().focal_length_px});
  }
  if (obs.size() < 2) {
    throw InputError((frame.name.empty() ? std::string("frame") : frame.name) +
                     ": fewer than 2 stars with an image: no attitude");
  }
  return attitude::solve_wahba(obs).sensor_from_reference;
}

namespace {

// The nearest rotation to `m` (the projection onto SO(3) through the SVD).
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

double rotation_angle_rad(const Eigen::Matrix3d& r) {
  return std::acos(std::clamp(0.5 * (r.trace() - 1.0), -1.0, 1.0));
}

std::string mounting_text(const Eigen::Matrix3d& base_from_head) {
  const frames::MountingAngles a = frames::mounting_angles_of(base_from_head);
  std::ostringstream m;
  m.precision(3);
  m << std::fixed << "elevation " << a.boresight_elevation_rad * kDegPerRad << " deg, azimuth "
    << a.boresight_azimuth_rad * kDegPerRad << " deg, rotation " << a.rotation_rad * kDegPerRad
    << " deg";
  return m.str();
}

}  // namespace

std::vector<CalibrationFrame> frames_in_head(std::span<const CalibrationFrame> frames,
                                             const Eigen::Matrix3d& base_from_head) {
  std::vector<CalibrationFrame> out(frames.begin(), frames.end());
  for (CalibrationFrame& f : out) {
    if (f.ned_from_base) f.ned_from_base = *f.ned_from_base * base_from_head;
    if (f.base_rate_rad_s) f.base_rate_rad_s = base_from_head.transpose() * *f.base_rate_rad_s;
    if (f.base_covariance_rad2) {
      f.base_covariance_rad2 =
          base_from_head.transpose() * *f.base_covariance_rad2 * base_from_head;
    }
  }
  return out;
}

namespace {

// The mounting each leading frame implies (see measured_mounting).
std::vector<Eigen::Matrix3d> mounting_votes(std::span<const CalibrationFrame> frames,
                                            const SensorModel& model) {
  std::vector<Eigen::Matrix3d> votes;
  for (const CalibrationFrame& frame : frames) {
    if (frame.reference_frame != ReferenceFrame::kObservedEnu || !frame.ned_from_base) continue;
    const Eigen::Matrix3d b_from_enu = base_from_enu(frame);
    std::vector<attitude::VectorObservation> obs;
    for (const MatchedStar& s : frame.stars) {
      const auto head = model.pixel_to_base_direction({s.x_px, s.y_px});
      if (!head) continue;
      obs.push_back(
          {*head, b_from_enu * s.reference_unit, s.sigma_px / model.geometry().focal_length_px});
    }
    if (obs.size() < 2) continue;
    // head_from_base of this frame, as base_from_head.
    votes.push_back(attitude::solve_wahba(obs).sensor_from_reference.transpose());
  }
  return votes;
}

std::optional<Eigen::Matrix3d> mean_rotation(const std::vector<Eigen::Matrix3d>& rotations) {
  if (rotations.empty()) return std::nullopt;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const Eigen::Matrix3d& r : rotations) sum += r;
  return nearest_rotation(sum);
}

}  // namespace

std::optional<Eigen::Matrix3d> measured_mounting(std::span<const CalibrationFrame> frames,
                                                 const SensorModel& model) {
  return mean_rotation(mounting_votes(frames, model));
}

namespace {

// Residual of one star in units of its sigma (see the header).
template <class Model>
struct StarCost {
  NominalGeometry geometry;
  std::array<double, Model::kNumParams> start;
  std::array<double, Model::kNumParams> scale;
  double x_px, y_px, sigma_px;
  std::array<double, 3> reference;
  // Leading mode with a time offset: the base rate (rad/s, in the head axes the frame's
  // attitude takes the reference into); the direction d becomes d - dt rate x d, dt in ms
  // (the block `dt_ms`). Zero otherwise.
  std::array<double, 3> rate{};

  template <typename T>
  bool operator()(const T* q, const T* attitude, const T* dt_ms, T* residual) const {
    T p[Model::kNumParams];
    for (int i = 0; i < Model::kNumParams; ++i) {
      const auto k = static_cast<std::size_t>(i);
      p[i] = T(start[k]) + T(scale[k]) * q[i];
    }
    const T ref[3] = {T(reference[0]), T(reference[1]), T(reference[2])};
    T r0[3];
    ceres::AngleAxisRotatePoint(attitude, ref, r0);
    const T dt = T(1e-3) * dt_ms[0];
    const T d[3] = {r0[0] - dt * (T(rate[1]) * r0[2] - T(rate[2]) * r0[1]),
                    r0[1] - dt * (T(rate[2]) * r0[0] - T(rate[0]) * r0[2]),
                    r0[2] - dt * (T(rate[0]) * r0[1] - T(rate[1]) * r0[0])};
    T mu, nu;
    if (!base_direction_to_tangent(d, &mu, &nu)) return false;
    if constexpr (std::is_same_v<Model, Physical>) {
      T xp, yp;
      if (!Model::tangent_to_pixel(p, geometry, mu, nu, &xp, &yp)) return false;
      residual[0] = (xp - x_px) / sigma_px;
      residual[1] = (yp - y_px) / sigma_px;
    } else {
      T mm, nn;
      if (!Model::pixel_to_tangent(p, geometry, T(x_px), T(y_px), &mm, &nn)) return false;
      residual[0] = (mm - mu) * geometry.focal_length_px / sigma_px;
      residual[1] = (nn - nu) * geometry.focal_length_px / sigma_px;
    }
    return true;
  }
};

// The prior of a leading frame's attitude (a per-frame base attitude with its covariance C,
// head axes): the whitened rotation from the stated attitude to the fitted one,
// L^-1 log(R R0^T) with C = L L^T.
struct AttitudePrior {
  std::array<double, 4> q0_inverse;  // the stated attitude's quaternion, inverted (w, x, y, z)
  Eigen::Matrix3d whitening;         // L^-1

  template <typename T>
  bool operator()(const T* attitude, T* residual) const {
    T q[4];
    ceres::AngleAxisToQuaternion(attitude, q);
    const T q0i[4] = {T(q0_inverse[0]), T(q0_inverse[1]), T(q0_inverse[2]), T(q0_inverse[3])};
    T dq[4];
    ceres::QuaternionProduct(q, q0i, dq);
    T v[3];
    ceres::QuaternionToAngleAxis(dq, v);
    for (int i = 0; i < 3; ++i) {
      residual[i] =
          T(whitening(i, 0)) * v[0] + T(whitening(i, 1)) * v[1] + T(whitening(i, 2)) * v[2];
    }
    return true;
  }
};

// Per parameter: the change that moves a point at the field edge by 1 px (5 x 5 grid).
template <class Model>
std::array<double, Model::kNumParams> effect_scales(const SensorModel& model) {
  const NominalGeometry& g = model.geometry();
  std::array<double, Model::kNumParams> p{};
  std::copy(model.params().begin(), model.params().end(), p.begin());
  std::vector<PixelPoint> pixels;
  std::vector<TangentPoint> tangents;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      const PixelPoint px{(g.width_px - 1) * i / 4.0, (g.height_px - 1) * j / 4.0};
      const auto t = model.pixel_to_tangent(px);
      if (!t) continue;
      pixels.push_back(px);
      tangents.push_back(*t);
    }
  }
  std::array<double, Model::kNumParams> s{};
  for (int k = 0; k < Model::kNumParams; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const double h = 1e-6 * std::max(std::fabs(p[uk]), 1.0);
    auto q = p;
    q[uk] += h;
    double largest = 0.0;
    for (std::size_t n = 0; n < pixels.size(); ++n) {
      if constexpr (std::is_same_v<Model, Physical>) {
        double x, y;
        if (!Model::tangent_to_pixel(q.data(), g, tangents[n].mu, tangents[n].nu, &x, &y)) continue;
        largest = std::max(largest, std::hypot(x - pixels[n].x_px, y - pixels[n].y_px));
      } else {
        double mu, nu;
        Model::pixel_to_tangent(q.data(), g, pixels[n].x_px, pixels[n].y_px, &mu, &nu);
        largest = std::max(
            largest, std::hypot(mu - tangents[n].mu, nu - tangents[n].nu) * g.focal_length_px);
      }
    }
    s[uk] = largest > 1e-12 ? h / largest : 1.0;
  }
  return s;
}

std::array<double, 3> angle_axis_of(const Eigen::Matrix3d& r) {
  std::array<double, 3> aa{};
  ceres::RotationMatrixToAngleAxis(r.data(), aa.data());
  return aa;
}

Eigen::Matrix3d matrix_of(const std::array<double, 3>& aa) {
  Eigen::Matrix3d r;
  ceres::AngleAxisToRotationMatrix(aa.data(), r.data());
  return r;
}

// Stops the solver when the caller's cancellation predicate turns true.
class CancelCallback : public ceres::IterationCallback {
 public:
  explicit CancelCallback(const std::function<bool()>& cancelled) : cancelled_(cancelled) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return cancelled_ && cancelled_() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<bool()>& cancelled_;
};

// The residuals of every star of the used frames at the current solution (inliers and
// earlier outliers), squared and summed over both axes, with where each star is.
struct StarResiduals {
  std::vector<std::pair<std::size_t, std::size_t>> where;  // frame, star
  std::vector<double> r2_all;
  std::vector<double> r2_inliers;
};

// The multi-frame fit of one model type, in its stages: which parameters are free, the
// frames and their starting attitudes, then rounds of (problem, solve, residuals, outlier
// rejection) until the inlier set is stable, and last the statistics and the covariance.
template <class Model>
class MultiFrameFitter {
 public:
  static constexpr int kN = Model::kNumParams;
  static constexpr std::size_t kNs = static_cast<std::size_t>(kN);

  MultiFrameFitter(std::span<const CalibrationFrame> frames, const MultiFrameOptions& options)
      : frames_(frames),
        options_(options),
        initial_(options.initial),
        g_(initial_.geometry()),
        names_(param_names(initial_.type())) {
    result_.model = initial_;
  }

  MultiFrameResult fit() {
    choose_free_parameters();
    if (options_.mode == CalibrationMode::kLeading) start_mounting(frames_);
    try {
      start_frames();
    } catch (const InputError& e) {
      if (!result_.measured_base_from_head || result_.mounting_replaced ||
          result_.mounting_discrepancy_rad <= options_.mounting_bound_rad) {
        throw;
      }
      std::ostringstream m;
      m.precision(3);
      m << std::fixed << e.what() << "; the frames imply a mounting "
        << result_.mounting_discrepancy_rad * kDegPerRad << " deg from the configured one ("
        << mounting_text(*result_.measured_base_from_head)
        << "): if the head is mounted so, configure it (`mounting`, --mounting)";
      throw InputError(m.str());
    }
    scale_ = effect_scales<Model>(initial_);
    std::copy(start_model().params().begin(), start_model().params().end(), start_.begin());
    for (int round = 0;; ++round) {
      std::array<double, kNs> q{};
      ceres::Problem problem{ceres::Problem::Options{}};
      build_problem(problem, q);
      solve(problem);
      // New start = solution (dt_ms_ is its own start).
      for (std::size_t k = 0; k < kNs; ++k) start_[k] += scale_[k] * q[k];
      const StarResiduals residuals = residuals_at_start();
      const int changed = reject_outliers(residuals);
      result_.rejection_rounds = round;
      if (changed == 0 || round >= options_.max_rejection_rounds) {
        final_statistics(residuals, changed);
        covariance(problem, q);
        return std::move(result_);
      }
    }
  }

 private:
  // The held parameters (the options' or the mode's defaults) and result_.param_free.
  void choose_free_parameters() {
    std::vector<std::string> fixed = options_.fixed_params;
    if (fixed.empty() && options_.use_default_fixed) {
      fixed = default_fixed_params(options_.mode, initial_.type());
    }
    result_.param_free.assign(kN, true);
    for (const std::string& f : fixed) {
      const auto it = std::find(names_.begin(), names_.end(), f);
      if (it == names_.end()) {
        throw_bad_value("fixed parameter", '"' + f + '"', "calibration options",
                        std::string("is not a parameter of the ") + initial_.name() + " model");
      }
      const int k = static_cast<int>(it - names_.begin());
      fixed_index_.push_back(k);
      result_.param_free[static_cast<std::size_t>(k)] = false;
    }
    free_params_ =
        static_cast<int>(std::count(result_.param_free.begin(), result_.param_free.end(), true));
  }

  // Frames, their attitude blocks and starting attitudes.
  void start_frames() {
    attitude_.resize(frames_.size());
    result_.frames.resize(frames_.size());
    for (std::size_t f = 0; f < frames_.size(); ++f) {
      const CalibrationFrame& frame = frames_[f];
      validate_frame(frame);
      FrameFit& ff = result_.frames[f];
      ff.name = frame.name.empty() ? "frame " + std::to_string(f) : frame.name;
      ff.inlier.assign(frame.stars.size(), true);
      const bool leading_frame = frame.reference_frame == ReferenceFrame::kObservedEnu;
      if (leading_frame != (options_.mode == CalibrationMode::kLeading)) {
        throw InputError(ff.name + ": " + to_string(frame.reference_frame) +
                         " references do not fit the " + to_string(options_.mode) + " mode");
      }
      if (options_.mode == CalibrationMode::kLeading) {
        // In the head frame (start_mounting): head_from_enu, held.
        check_references_in_field(frame, start_model(), Eigen::Matrix3d::Identity());
        ff.base_from_reference = base_from_enu(frame);
        if (frame.stars.size() < 3) {
          result_.warnings.push_back(ff.name + ": only " + std::to_string(frame.stars.size()) +
                                     " matched stars");
        }
      } else {
        if (static_cast<int>(frame.stars.size()) < options_.min_stars_per_frame) {
          ff.used = false;
          result_.warnings.push_back(
              ff.name + ": " + std::to_string(frame.stars.size()) +
              " matched stars are too few for an attitude and a calibration (at least " +
              std::to_string(options_.min_stars_per_frame) + "); frame not used");
          continue;
        }
        ff.base_from_reference = solve_frame_attitude(frame, initial_);
        if (first_optical_ < 0) first_optical_ = static_cast<int>(f);
      }
      attitude_[f] = angle_axis_of(ff.base_from_reference);
      if (options_.mode == CalibrationMode::kLeading) {
        prior_attitude_.resize(frames_.size());
        prior_attitude_[f] = attitude_[f];
      }
    }
  }

  // Leading mode: the mounting (bootstrap, see the header), the frames taken into the head
  // frame through it (head_frames_, which frames_ then views), and the physical model's
  // rotation started from the difference between the mounting kept and the measured one.
  void start_mounting(std::span<const CalibrationFrame> given) {
    result_.base_from_head = options_.base_from_head;
    Eigen::Matrix3d start_turn = Eigen::Matrix3d::Identity();  // head' = start_turn head
    double spread_rad = 0.0;
    std::size_t votes = 0;
    if (options_.bootstrap_mounting) {
      const std::vector<Eigen::Matrix3d> v = mounting_votes(given, initial_);
      result_.measured_base_from_head = mean_rotation(v);
      votes = v.size();
      for (const Eigen::Matrix3d& r : v) {
        spread_rad = std::max(spread_rad,
                              rotation_angle_rad(result_.measured_base_from_head->transpose() * r));
      }
    }
    // The frames' mounting replaces a contradicted one only when at least two frames agree on
    // it (within the bound): one frame, or frames that disagree (a wrong site or time turns
    // with the sky), leave the contradiction an error (check_references_in_field).
    bool trusted = votes >= 2 && spread_rad <= options_.mounting_bound_rad;
    // Only a turn about the configured boresight is taken from the frames: a boresight of its
    // own (elevation, azimuth) cannot be told from a wrong site or time over a short run, so
    // that contradiction stays an error, naming the mounting the frames imply.
    if (result_.measured_base_from_head) {
      const double boresight_rad = std::acos(
          std::clamp(frames::boresight_in_base(options_.base_from_head)
                         .dot(frames::boresight_in_base(*result_.measured_base_from_head)),
                     -1.0, 1.0));
      if (boresight_rad > options_.mounting_bound_rad) trusted = false;
    }
    if (result_.measured_base_from_head) {
      const Eigen::Matrix3d& measured = *result_.measured_base_from_head;
      result_.mounting_discrepancy_rad =
          rotation_angle_rad(options_.base_from_head.transpose() * measured);
      if (result_.mounting_discrepancy_rad > options_.mounting_bound_rad && trusted) {
        result_.mounting_replaced = true;
        result_.base_from_head = measured;
        std::ostringstream m;
        m.precision(3);
        m << std::fixed << "the configured mounting (" << mounting_text(options_.base_from_head)
          << ") contradicts the frames by " << result_.mounting_discrepancy_rad * kDegPerRad
          << " deg (more than the bound " << options_.mounting_bound_rad * kDegPerRad
          << " deg): fitted with the mounting the lost-in-space solutions imply ("
          << mounting_text(measured) << ")";
        result_.warnings.push_back(m.str());
      } else if (result_.mounting_discrepancy_rad <= options_.mounting_bound_rad) {
        start_turn = options_.base_from_head.transpose() * measured;
      }
    }
    if constexpr (std::is_same_v<Model, Physical>) {
      // d_head = B R(r) v_C with B the nominal detector mounting: R(r') = B^T T B R(r).
      const Eigen::Matrix3d b = frames::nominal_base_from_detector();
      std::vector<double> p(initial_.params().begin(), initial_.params().end());
      std::array<double, 3> r = {p[9], p[10], p[11]};
      r = angle_axis_of(nearest_rotation(b.transpose() * start_turn * b * matrix_of(r)));
      std::copy(r.begin(), r.end(), p.begin() + 9);
      start_model_.emplace(initial_.type(), g_, std::move(p), "bootstrapped start");
    }
    per_frame_base_attitudes_ =
        std::any_of(given.begin(), given.end(), [](const CalibrationFrame& f) {
          return f.base_rate_rad_s.has_value() ||
                 (f.ned_from_base && !f.ned_from_base->isIdentity(0.0));
        });
    head_frames_ = frames_in_head(given, result_.base_from_head);
    frames_ = head_frames_;
    if (options_.estimate_time_offset &&
        std::none_of(head_frames_.begin(), head_frames_.end(),
                     [](const CalibrationFrame& f) { return f.base_rate_rad_s.has_value(); })) {
      throw InputError(
          "calibration: a time offset cannot be estimated without the base's rate (no frame "
          "has a per-frame base attitude)");
    }
  }

  const SensorModel& start_model() const { return start_model_ ? *start_model_ : initial_; }

  StarCost<Model> cost_of(std::size_t f, const MatchedStar& s) const {
    std::array<double, 3> rate{};
    if (frames_[f].base_rate_rad_s) {
      rate = {frames_[f].base_rate_rad_s->x(), frames_[f].base_rate_rad_s->y(),
              frames_[f].base_rate_rad_s->z()};
    }
    return StarCost<Model>{g_,
                           start_,
                           scale_,
                           s.x_px,
                           s.y_px,
                           s.sigma_px,
                           {s.reference_unit.x(), s.reference_unit.y(), s.reference_unit.z()},
                           rate};
  }

  // The problem of one round: the model block (held parameters through a subset manifold),
  // one attitude block per used frame (held in leading mode, and the gauge frame of
  // affine6/poly14 in optical mode), one robust residual per inlier star.
  void build_problem(ceres::Problem& problem, std::array<double, kNs>& q) {
    problem.AddParameterBlock(q.data(), kN);
    if (!fixed_index_.empty() && static_cast<int>(fixed_index_.size()) < kN) {
      problem.SetManifold(q.data(), new ceres::SubsetManifold(kN, fixed_index_));
    } else if (static_cast<int>(fixed_index_.size()) >= kN) {
      problem.SetParameterBlockConstant(q.data());
    }
    problem.AddParameterBlock(&dt_ms_, 1);
    if (!time_offset_free()) problem.SetParameterBlockConstant(&dt_ms_);
    residual_frame_.clear();
    int residual_stars = 0, free_attitudes = 0, attitude_priors = 0;
    for (std::size_t f = 0; f < frames_.size(); ++f) {
      if (!result_.frames[f].used) continue;
      problem.AddParameterBlock(attitude_[f].data(), 3);
      const bool leading = options_.mode == CalibrationMode::kLeading;
      const bool hold =
          (leading && !frames_[f].base_covariance_rad2) ||
          (static_cast<int>(f) == first_optical_ && initial_.type() != SensorModelType::kPhysical);
      if (leading && !hold) {
        // A per-frame base attitude with its uncertainty: the frame's attitude is fitted to
        // its stars under the prior of the stated one.
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<AttitudePrior, 3, 3>(new AttitudePrior(prior_of(f))),
            nullptr, attitude_[f].data());
        ++attitude_priors;
      }
      if (hold) {
        problem.SetParameterBlockConstant(attitude_[f].data());
      } else {
        ++free_attitudes;
      }
      for (std::size_t i = 0; i < frames_[f].stars.size(); ++i) {
        if (!result_.frames[f].inlier[i]) continue;
        auto* cost = new ceres::AutoDiffCostFunction<StarCost<Model>, 2, kN, 3, 1>(
            new StarCost<Model>(cost_of(f, frames_[f].stars[i])));
        ceres::LossFunction* loss = nullptr;
        if (options_.loss == RobustLoss::kHuber) {
          loss = new ceres::HuberLoss(options_.loss_scale_sigma);
        }
        if (options_.loss == RobustLoss::kCauchy) {
          loss = new ceres::CauchyLoss(options_.loss_scale_sigma);
        }
        problem.AddResidualBlock(cost, loss, q.data(), attitude_[f].data(), &dt_ms_);
        residual_frame_.push_back(f);
        ++residual_stars;
      }
    }
    result_.degrees_of_freedom = 2 * residual_stars + 3 * attitude_priors - free_params_ -
                                 3 * free_attitudes - (time_offset_free() ? 1 : 0);
    attitudes_free_ = attitude_priors > 0;
    if (result_.degrees_of_freedom <= 0) {
      std::ostringstream m;
      m << "calibration: " << residual_stars << " stars (" << 2 * residual_stars
        << " equations) are too few for " << free_params_ << " model parameters and "
        << free_attitudes << " frame attitudes";
      throw InputError(m.str());
    }
  }

  void solve(ceres::Problem& problem) {
    ceres::Solver::Options so;
    so.linear_solver_type = options_.mode == CalibrationMode::kOptical || attitudes_free_
                                ? ceres::DENSE_SCHUR
                                : ceres::DENSE_QR;
    so.max_num_iterations = 200;
    so.function_tolerance = 1e-14;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-14;
    so.num_threads = 1;
    if (options_.max_solver_time_s > 0.0) {
      so.max_solver_time_in_seconds = options_.max_solver_time_s;
    }
    CancelCallback cancel_callback(options_.cancelled);
    if (options_.cancelled) so.callbacks.push_back(&cancel_callback);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (options_.cancelled && options_.cancelled()) throw InputError("calibration: cancelled");
    result_.solver_iterations += static_cast<int>(summary.iterations.size());
    result_.converged = summary.termination_type == ceres::CONVERGENCE;
    if (!summary.IsSolutionUsable()) {
      throw InputError("calibration: the solver failed: " + summary.message);
    }
  }

  StarResiduals residuals_at_start() const {
    StarResiduals out;
    const std::array<double, kNs> zero{};
    for (std::size_t f = 0; f < frames_.size(); ++f) {
      if (!result_.frames[f].used) continue;
      for (std::size_t i = 0; i < frames_[f].stars.size(); ++i) {
        double r[2] = {1e6, 1e6};
        cost_of(f, frames_[f].stars[i])(zero.data(), attitude_[f].data(), &dt_ms_, r);
        const double r2 = r[0] * r[0] + r[1] * r[1];
        out.where.emplace_back(f, i);
        out.r2_all.push_back(r2);
        if (result_.frames[f].inlier[i]) out.r2_inliers.push_back(r2);
      }
    }
    return out;
  }

  // Stars above outlier_sigma times the robust residual scale (from the median of the
  // inliers) become outliers, the others inliers; returns how many changed.
  int reject_outliers(const StarResiduals& residuals) {
    std::vector<double> sorted = residuals.r2_inliers;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                     sorted.end());
    // Median of chi-square(2) is 2 ln 2.
    const double robust_scale = std::sqrt(sorted[sorted.size() / 2] / (2.0 * std::log(2.0)));
    const double threshold = options_.outlier_sigma * std::max(robust_scale, 1.0);
    int changed = 0;
    for (std::size_t n = 0; n < residuals.where.size(); ++n) {
      const bool inlier = std::sqrt(residuals.r2_all[n]) <= threshold;
      auto ref = result_.frames[residuals.where[n].first].inlier[residuals.where[n].second];
      if (ref != inlier) {
        ref = inlier;
        ++changed;
      }
    }
    return changed;
  }

  // Final statistics on this round's problem (its inliers), the frames' attitudes, the model.
  void final_statistics(const StarResiduals& residuals, int changed) {
    double sum_px2 = 0.0;
    chi2_ = 0.0;
    int n_in = 0;
    result_.outliers_rejected = 0;
    for (std::size_t n = 0; n < residuals.where.size(); ++n) {
      const auto [f, i] = residuals.where[n];
      if (result_.frames[f].inlier[i]) {
        chi2_ += residuals.r2_all[n];
        const double sig = frames_[f].stars[i].sigma_px;
        sum_px2 += residuals.r2_all[n] * sig * sig;
        ++n_in;
      } else {
        ++result_.outliers_rejected;
      }
    }
    for (FrameFit& ff : result_.frames) {
      ff.stars_used = static_cast<int>(std::count(ff.inlier.begin(), ff.inlier.end(), true));
      ff.stars_rejected = static_cast<int>(ff.inlier.size()) - ff.stars_used;
      if (!ff.used) ff.stars_used = 0;
    }
    for (std::size_t f = 0; f < frames_.size(); ++f) {
      if (result_.frames[f].used) result_.frames[f].base_from_reference = matrix_of(attitude_[f]);
    }
    result_.stars_used = n_in;
    result_.chi_square = chi2_;
    result_.rms_px = n_in > 0 ? std::sqrt(sum_px2 / (2.0 * n_in)) : 0.0;
    result_.model = SensorModel(
        initial_.type(), g_, std::vector<double>(start_.begin(), start_.end()), "multi-frame fit");
    if (time_offset_free()) result_.time_offset_s = 1e-3 * dt_ms_;
    if (changed != 0) {
      result_.warnings.push_back("outlier rejection stopped after " +
                                 std::to_string(options_.max_rejection_rounds) +
                                 " rounds with the inlier set still changing");
    }
  }

  // The parameter covariance (scaled by the reduced chi-square when above 1) and the
  // observability warnings. The problem's residuals were evaluated at q (the solution),
  // which is what the covariance is taken at; the inlier set may have changed on the last
  // round only when the round limit stopped it.
  void covariance(ceres::Problem& problem, std::array<double, kNs>& q) {
    result_.covariance = Eigen::MatrixXd::Zero(kN, kN);
    result_.sigma_effect_px.assign(kN, 0.0);
    if (!options_.compute_covariance || free_params_ <= 0) return;
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;  // rank deficiency = Compute() false
    co.null_space_rank = 0;
    co.min_reciprocal_condition_number = 1e-14;
    co.num_threads = 1;
    ceres::Covariance covariance(co);
    std::vector<std::pair<const double*, const double*>> blocks = {{q.data(), q.data()}};
    if (time_offset_free()) blocks.push_back({&dt_ms_, &dt_ms_});
    result_.covariance_ok = covariance.Compute(blocks, &problem);
    if (!result_.covariance_ok) {
      result_.warnings.push_back(
          "the parameter covariance is rank deficient: some parameter combination is not "
          "observable from these data (too few stars, or stars in one part of the field); "
          "hold parameters or add frames");
      return;
    }
    // In the tangent space of the subset manifold (the free parameters), then placed into
    // the full matrix by hand (zeros for the held parameters).
    std::vector<int> free_index;
    for (int k = 0; k < kN; ++k) {
      if (result_.param_free[static_cast<std::size_t>(k)]) free_index.push_back(k);
    }
    const int nf = static_cast<int>(free_index.size());
    std::vector<double> tangent(static_cast<std::size_t>(nf * nf), 0.0);
    if (nf == kN) {
      covariance.GetCovarianceBlock(q.data(), q.data(), tangent.data());
    } else {
      covariance.GetCovarianceBlockInTangentSpace(q.data(), q.data(), tangent.data());
    }
    Eigen::Matrix<double, kN, kN> cq = Eigen::Matrix<double, kN, kN>::Zero();
    for (int a = 0; a < nf; ++a) {
      for (int b = 0; b < nf; ++b) {
        cq(free_index[static_cast<std::size_t>(a)], free_index[static_cast<std::size_t>(b)]) =
            tangent[static_cast<std::size_t>(a * nf + b)];
      }
    }
    const double inflation = std::max(1.0, chi2_ / std::max(1, result_.degrees_of_freedom));
    cq *= inflation;
    double var_dt_ms2 = 0.0;
    if (time_offset_free()) {
      covariance.GetCovarianceBlock(&dt_ms_, &dt_ms_, &var_dt_ms2);
      var_dt_ms2 *= inflation;
    }
    if (per_frame_base_attitudes() && !attitudes_free_) {
      // An INS's error is common to the stars of a frame: the frame-clustered (sandwich)
      // covariance sees it; kept when larger than the one from the stars' sigmas.
      if (const auto clustered = clustered_covariance(problem, q, free_index)) {
        const int n = static_cast<int>(clustered->rows());
        Eigen::MatrixXd standard(n, n);
        for (int a = 0; a < nf; ++a) {
          for (int b = 0; b < nf; ++b) {
            standard(a, b) = cq(free_index[static_cast<std::size_t>(a)],
                                free_index[static_cast<std::size_t>(b)]);
          }
        }
        if (n > nf) standard(nf, nf) = var_dt_ms2;
        if (clustered->trace() > standard.trace()) {
          for (int a = 0; a < nf; ++a) {
            for (int b = 0; b < nf; ++b) {
              cq(free_index[static_cast<std::size_t>(a)], free_index[static_cast<std::size_t>(b)]) =
                  (*clustered)(a, b);
            }
          }
          if (n > nf) var_dt_ms2 = std::max(var_dt_ms2, (*clustered)(nf, nf));
          result_.frame_clustered_covariance = true;
        }
      }
    }
    if (time_offset_free())
      result_.time_offset_sigma_s = 1e-3 * std::sqrt(std::max(0.0, var_dt_ms2));
    for (int a = 0; a < kN; ++a) {
      result_.sigma_effect_px[static_cast<std::size_t>(a)] = std::sqrt(std::max(0.0, cq(a, a)));
      for (int b = 0; b < kN; ++b) {
        result_.covariance(a, b) =
            scale_[static_cast<std::size_t>(a)] * scale_[static_cast<std::size_t>(b)] * cq(a, b);
      }
    }
    warn_unobservable();
  }

  // True when the frames carry per-frame base attitudes (a base rate: from an INS).
  bool per_frame_base_attitudes() const { return per_frame_base_attitudes_; }

  // The prior of frame f's attitude: its starting (stated) attitude and covariance.
  AttitudePrior prior_of(std::size_t f) const {
    AttitudePrior p;
    std::array<double, 4> q0{};
    ceres::AngleAxisToQuaternion(prior_attitude_[f].data(), q0.data());
    p.q0_inverse = {q0[0], -q0[1], -q0[2], -q0[3]};
    Eigen::Matrix3d c = *frames_[f].base_covariance_rad2;
    c += Eigen::Matrix3d::Identity() * 1e-24;  // a zero axis stays invertible
    const Eigen::LLT<Eigen::Matrix3d> llt(c);
    p.whitening = llt.matrixL().solve(Eigen::Matrix3d::Identity());
    return p;
  }

  // The frame-clustered covariance of the free model parameters (tangent space, in q units)
  // and, when fitted, of dt_ms (last): H^-1 (sum_f g_f g_f^T) H^-1 F / (F - 1), with H = J^T J
  // and g_f = J_f^T r_f over the residuals of frame f. nullopt with fewer than 10 frames or a
  // singular H.
  std::optional<Eigen::MatrixXd> clustered_covariance(ceres::Problem& problem,
                                                      std::array<double, kNs>& q,
                                                      const std::vector<int>& free_index) {
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = {q.data()};
    if (time_offset_free()) eo.parameter_blocks.push_back(&dt_ms_);
    eo.num_threads = 1;
    double cost = 0.0;
    std::vector<double> residuals;
    ceres::CRSMatrix jacobian;
    if (!problem.Evaluate(eo, &cost, &residuals, nullptr, &jacobian)) return std::nullopt;
    const int n = jacobian.num_cols;
    if (n != static_cast<int>(free_index.size()) + (time_offset_free() ? 1 : 0) ||
        jacobian.num_rows != 2 * static_cast<int>(residual_frame_.size())) {
      return std::nullopt;
    }
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
    std::vector<Eigen::VectorXd> g(frames_.size(), Eigen::VectorXd::Zero(n));
    Eigen::VectorXd row(n);
    for (int i = 0; i < jacobian.num_rows; ++i) {
      row.setZero();
      for (int k = jacobian.rows[static_cast<std::size_t>(i)];
           k < jacobian.rows[static_cast<std::size_t>(i) + 1]; ++k) {
        row(jacobian.cols[static_cast<std::size_t>(k)]) =
            jacobian.values[static_cast<std::size_t>(k)];
      }
      h += row * row.transpose();
      g[residual_frame_[static_cast<std::size_t>(i / 2)]] +=
          row * residuals[static_cast<std::size_t>(i)];
    }
    Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(n, n);
    int clusters = 0;
    for (std::size_t f = 0; f < g.size(); ++f) {
      if (!result_.frames[f].used || g[f].isZero(0.0)) continue;
      meat += g[f] * g[f].transpose();
      ++clusters;
    }
    if (clusters < 10) return std::nullopt;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(h);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return std::nullopt;
    const Eigen::MatrixXd h_inv = ldlt.solve(Eigen::MatrixXd::Identity(n, n));
    return Eigen::MatrixXd(h_inv * meat * h_inv * (clusters / (clusters - 1.0)));
  }

  void warn_unobservable() {
    for (std::size_t a = 0; a < kNs; ++a) {
      if (result_.param_free[a] && result_.sigma_effect_px[a] > options_.unobservable_px) {
        std::ostringstream m;
        m.precision(2);
        m << "parameter " << names_[a]
          << " is not observable from these data: its 1-sigma uncertainty moves stars at "
             "the field edge by "
          << result_.sigma_effect_px[a] << " px (more than " << options_.unobservable_px
          << " px); add frames or stars spread over the field, or hold it";
        result_.warnings.push_back(m.str());
      }
    }
  }

  std::span<const CalibrationFrame> frames_;
  const MultiFrameOptions& options_;
  const SensorModel& initial_;
  const NominalGeometry& g_;
  const std::vector<std::string> names_;
  MultiFrameResult result_;
  std::vector<int> fixed_index_;
  int free_params_ = 0;
  std::vector<std::array<double, 3>> attitude_;  // per frame, angle-axis base_from_reference
  int first_optical_ = -1;                       // optical mode: the first used frame
  double dt_ms_ = 0.0;                           // the time offset, ms (held at 0 unless fitted)
  std::vector<CalibrationFrame> head_frames_;    // leading: the frames in the head frame
  std::vector<std::size_t> residual_frame_;      // per residual block (star): its frame
  bool per_frame_base_attitudes_ = false;        // leading: not every base leveled (identity)
  bool attitudes_free_ = false;  // leading: frames' attitudes fitted under their priors
  std::vector<std::array<double, 3>> prior_attitude_;  // leading: each frame's stated attitude
  std::optional<SensorModel> start_model_;             // the physical start turned by the bootstrap

  bool time_offset_free() const {
    return options_.mode == CalibrationMode::kLeading && options_.estimate_time_offset;
  }
  std::array<double, kNs> scale_{};
  std::array<double, kNs> start_{};
  double chi2_ = 0.0;
};

}  // namespace

std::vector<double> parameter_effect_scales(const SensorModel& model) {
  return visit_model(model.type(), [&]<typename Model>() {
    const auto s = effect_scales<Model>(model);
    return std::vector<double>(s.begin(), s.end());
  });
}

MultiFrameResult fit_multi_frame(std::span<const CalibrationFrame> frames,
                                 const MultiFrameOptions& options) {
  if (frames.empty()) throw InputError("calibration: no frames given");
  return visit_model(options.initial.type(), [&]<typename Model>() {
    return MultiFrameFitter<Model>(frames, options).fit();
  });
}

}  // namespace startrack::calib
