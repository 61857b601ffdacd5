#include "core/calib/head_set_fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/SVD>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::calib {

namespace {

constexpr int kN = Physical::kNumParams;
constexpr std::size_t kNs = static_cast<std::size_t>(kN);

// One star of one head at one epoch, in units of its sigma: reference -> base (the epoch's
// attitude) -> head (nominal installation, then the correction c) -> pixel (the lens).
struct HeadStarCost {
  NominalGeometry geometry;
  std::array<double, kNs> start;
  std::array<double, kNs> scale;
  Eigen::Matrix3d head_nominal_from_base;  // nominal_base_from_head^T
  double x_px, y_px, sigma_px;
  std::array<double, 3> reference;

  template <typename T>
  bool operator()(const T* q, const T* correction, const T* attitude, T* residual) const {
    T p[kN];
    for (std::size_t k = 0; k < kNs; ++k) p[k] = T(start[k]) + T(scale[k]) * q[k];
    const T ref[3] = {T(reference[0]), T(reference[1]), T(reference[2])};
    T base[3];
    ceres::AngleAxisRotatePoint(attitude, ref, base);
    T nominal[3];
    for (int r = 0; r < 3; ++r) {
      nominal[r] = T(head_nominal_from_base(r, 0)) * base[0] +
                   T(head_nominal_from_base(r, 1)) * base[1] +
                   T(head_nominal_from_base(r, 2)) * base[2];
    }
    // base_from_head = nominal * R(c): head = R(c)^T nominal^T base = R(-c) (...).
    const T inverse[3] = {-correction[0], -correction[1], -correction[2]};
    T head[3];
    ceres::AngleAxisRotatePoint(inverse, nominal, head);
    T mu, nu;
    if (!base_direction_to_tangent(head, &mu, &nu)) return false;
    T xp, yp;
    if (!Physical::tangent_to_pixel(p, geometry, mu, nu, &xp, &yp)) return false;
    residual[0] = (xp - x_px) / sigma_px;
    residual[1] = (yp - y_px) / sigma_px;
    return true;
  }
};

std::array<double, 3> angle_axis_of(const Eigen::Matrix3d& r) {
  std::array<double, 3> aa{};
  ceres::RotationMatrixToAngleAxis(r.data(), aa.data());
  return aa;
}

Eigen::Matrix3d matrix_of(const double* aa) {
  Eigen::Matrix3d r;
  ceres::AngleAxisToRotationMatrix(aa, r.data());
  return r;
}

// The rotation nearest (Frobenius) to a sum of rotations: their chordal mean.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

std::vector<std::string> set_default_fixed() {
  return {"cx_px", "cy_px", "k3", "rx_rad", "ry_rad", "rz_rad"};
}

// The joint fit in its stages, as multi_frame_fit.cpp's fitter: free parameters, starting
// attitudes and corrections, rounds of (problem, solve, residuals, rejection), statistics,
// covariance.
class HeadSetFitter {
 public:
  HeadSetFitter(std::span<const HeadSetHead> heads, const HeadSetOptions& options)
      : heads_(heads), options_(options), mode_(options.fit.mode) {}

  HeadSetFit fit() {
    check_input();
    choose_free_parameters();
    start();
    for (int round = 0;; ++round) {
      std::vector<std::array<double, kNs>> q(heads_.size(), std::array<double, kNs>{});
      ceres::Problem problem{ceres::Problem::Options{}};
      build_problem(problem, q);
      solve(problem);
      for (std::size_t h = 0; h < heads_.size(); ++h) {
        for (std::size_t k = 0; k < kNs; ++k) start_[h][k] += scale_[h][k] * q[h][k];
      }
      const int changed = reject_outliers();
      if (changed == 0 || round >= options_.fit.max_rejection_rounds) {
        if (changed != 0) {
          result_.warnings.push_back("outlier rejection stopped after " +
                                     std::to_string(options_.fit.max_rejection_rounds) +
                                     " rounds with the inlier set still changing");
        }
        statistics();
        covariance(problem, q);
        return std::move(result_);
      }
    }
  }

 private:
  std::size_t epochs() const { return heads_.front().frames.size(); }

  void check_input() {
    if (heads_.empty()) throw InputError("set calibration: no heads given");
    if (options_.reference_head >= heads_.size()) {
      throw_bad_value("reference head", std::to_string(options_.reference_head),
                      "set calibration options",
                      "is not one of the " + std::to_string(heads_.size()) + " heads");
    }
    for (const HeadSetHead& h : heads_) {
      if (h.initial.type() != SensorModelType::kPhysical) {
        throw InputError("set calibration: head " + h.id + ": the " + h.initial.name() +
                         " model has no installation to correct; the set calibration fits "
                         "physical models");
      }
      if (h.frames.size() != epochs()) {
        throw InputError("set calibration: head " + h.id + " has " +
                         std::to_string(h.frames.size()) + " frames, head " + heads_.front().id +
                         " " + std::to_string(epochs()) + ": every head needs one frame per epoch");
      }
      checked_rotation(h.nominal_base_from_head, "set calibration: head " + h.id);
      for (const CalibrationFrame& f : h.frames) {
        validate_frame(f);
        const bool leading_frame = f.reference_frame == ReferenceFrame::kObservedEnu;
        if (leading_frame != (mode_ == CalibrationMode::kLeading)) {
          throw InputError("set calibration: head " + h.id + ": " + f.name + ": " +
                           to_string(f.reference_frame) + " references do not fit the " +
                           to_string(mode_) + " mode");
        }
      }
    }
    if (epochs() == 0) throw InputError("set calibration: no frames given");
  }

  static void checked_rotation(const Eigen::Matrix3d& r, const std::string& source) {
    if (!r.allFinite() || (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-9 ||
        r.determinant() < 0) {
      throw InputError(source + ": the nominal installation is not a proper rotation");
    }
  }

  void choose_free_parameters() {
    std::vector<std::string> fixed = options_.fit.fixed_params;
    if (fixed.empty() && options_.fit.use_default_fixed) fixed = set_default_fixed();
    const std::vector<std::string> names = param_names(SensorModelType::kPhysical);
    param_free_.assign(kNs, true);
    for (const std::string& f : fixed) {
      const auto it = std::find(names.begin(), names.end(), f);
      if (it == names.end()) {
        throw_bad_value("fixed parameter", '"' + f + '"', "set calibration options",
                        "is not a parameter of the physical model");
      }
      const int k = static_cast<int>(it - names.begin());
      fixed_index_.push_back(k);
      param_free_[static_cast<std::size_t>(k)] = false;
    }
    std::sort(fixed_index_.begin(), fixed_index_.end());
    free_params_ = static_cast<int>(std::count(param_free_.begin(), param_free_.end(), true));
  }

  bool usable(std::size_t h, std::size_t k) const {
    return static_cast<int>(heads_[h].frames[k].stars.size()) >= options_.fit.min_stars_per_frame;
  }

  bool correction_held(std::size_t h) const {
    return mode_ == CalibrationMode::kOptical && h == options_.reference_head;
  }

  // Starting lens = each head's initial model; starting corrections from the heads' own
  // Wahba attitudes at common epochs (optical), or from the known base attitude (leading);
  // starting epoch attitudes from the reference head (optical) or known (leading).
  void start() {
    const std::size_t nh = heads_.size(), ne = epochs();
    result_.mode = mode_;
    result_.reference_head = options_.reference_head;
    start_.resize(nh);
    scale_.resize(nh);
    correction_.assign(nh, std::array<double, 3>{});
    inlier_.resize(nh);
    used_.assign(nh, std::vector<bool>(ne, false));
    for (std::size_t h = 0; h < nh; ++h) {
      const auto p = heads_[h].initial.params();
      std::copy(p.begin(), p.end(), start_[h].begin());
      const std::vector<double> s = parameter_effect_scales(heads_[h].initial);
      std::copy(s.begin(), s.end(), scale_[h].begin());
      inlier_[h].resize(ne);
      for (std::size_t k = 0; k < ne; ++k) {
        inlier_[h][k].assign(heads_[h].frames[k].stars.size(), true);
        used_[h][k] = usable(h, k);
        if (!used_[h][k] && !heads_[h].frames[k].stars.empty()) {
          result_.warnings.push_back("head " + heads_[h].id + ": " + heads_[h].frames[k].name +
                                     ": " + std::to_string(heads_[h].frames[k].stars.size()) +
                                     " matched stars are too few; frame not used");
        }
      }
    }
    // Own attitudes: head_from_reference per usable (head, epoch).
    std::vector<std::vector<std::optional<Eigen::Matrix3d>>> own(
        nh, std::vector<std::optional<Eigen::Matrix3d>>(ne));
    for (std::size_t h = 0; h < nh; ++h) {
      for (std::size_t k = 0; k < ne; ++k) {
        if (!used_[h][k]) continue;
        own[h][k] = solve_frame_attitude(heads_[h].frames[k], heads_[h].initial);
      }
    }
    attitude_.assign(mode_ == CalibrationMode::kLeading ? nh * ne : ne, std::array<double, 3>{});
    result_.base_from_reference.assign(ne, Eigen::Matrix3d::Identity());
    result_.epoch_used.assign(ne, false);
    if (mode_ == CalibrationMode::kLeading) {
      // Known base attitudes; correction start: mean of nominal^T base_from_enu own^T.
      for (std::size_t h = 0; h < nh; ++h) {
        Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
        for (std::size_t k = 0; k < ne; ++k) {
          const Eigen::Matrix3d known = base_from_enu(heads_[h].frames[k]);
          attitude_[h * ne + k] = angle_axis_of(known);
          if (!used_[h][k]) continue;
          if (!result_.epoch_used[k]) result_.base_from_reference[k] = known;
          result_.epoch_used[k] = true;
          // The frame's own attitude: of the head from ENU, through the starting lens.
          sum += heads_[h].nominal_base_from_head.transpose() * known *
                 solve_frame_attitude(heads_[h].frames[k], heads_[h].initial).transpose();
        }
        if (sum.norm() > 0) correction_[h] = angle_axis_of(nearest_rotation(sum));
      }
      return;
    }
    const std::size_t ref = options_.reference_head;
    for (std::size_t h = 0; h < nh; ++h) {
      if (h == ref) continue;
      Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
      for (std::size_t k = 0; k < ne; ++k) {
        if (!own[h][k] || !own[ref][k]) continue;
        // base_from_ref = N_ref own_ref = N_h R(c_h) own_h.
        sum += heads_[h].nominal_base_from_head.transpose() * heads_[ref].nominal_base_from_head *
               *own[ref][k] * own[h][k]->transpose();
      }
      if (sum.norm() == 0) {
        throw InputError("set calibration: head " + heads_[h].id +
                         " shares no usable epoch with the reference head " + heads_[ref].id +
                         ": its alignment relative to it is not observable");
      }
      correction_[h] = angle_axis_of(nearest_rotation(sum));
    }
    for (std::size_t k = 0; k < ne; ++k) {
      for (std::size_t h = 0; h < nh; ++h) {
        if (!own[h][k]) continue;
        const std::size_t first = own[ref][k] ? ref : h;
        result_.base_from_reference[k] = heads_[first].nominal_base_from_head *
                                         matrix_of(correction_[first].data()) * *own[first][k];
        result_.epoch_used[k] = true;
        break;
      }
      attitude_[k] = angle_axis_of(result_.base_from_reference[k]);
    }
  }

  double* attitude_block(std::size_t h, std::size_t k) {
    return attitude_[mode_ == CalibrationMode::kLeading ? h * epochs() + k : k].data();
  }
  const double* attitude_block(std::size_t h, std::size_t k) const {
    return attitude_[mode_ == CalibrationMode::kLeading ? h * epochs() + k : k].data();
  }

  HeadStarCost cost_of(std::size_t h, const MatchedStar& s) const {
    return HeadStarCost{heads_[h].initial.geometry(),
                        start_[h],
                        scale_[h],
                        heads_[h].nominal_base_from_head.transpose(),
                        s.x_px,
                        s.y_px,
                        s.sigma_px,
                        {s.reference_unit.x(), s.reference_unit.y(), s.reference_unit.z()}};
  }

  void build_problem(ceres::Problem& problem, std::vector<std::array<double, kNs>>& q) {
    int residual_stars = 0, free_attitudes = 0, free_corrections = 0;
    for (std::size_t h = 0; h < heads_.size(); ++h) {
      problem.AddParameterBlock(q[h].data(), kN);
      if (static_cast<int>(fixed_index_.size()) >= kN) {
        problem.SetParameterBlockConstant(q[h].data());
      } else if (!fixed_index_.empty()) {
        problem.SetManifold(q[h].data(), new ceres::SubsetManifold(kN, fixed_index_));
      }
      problem.AddParameterBlock(correction_[h].data(), 3);
      if (correction_held(h)) {
        problem.SetParameterBlockConstant(correction_[h].data());
      } else {
        ++free_corrections;
      }
    }
    std::vector<bool> attitude_added(attitude_.size(), false);
    for (std::size_t h = 0; h < heads_.size(); ++h) {
      for (std::size_t k = 0; k < epochs(); ++k) {
        if (!used_[h][k]) continue;
        double* a = attitude_block(h, k);
        const auto ai = static_cast<std::size_t>((a - attitude_.front().data()) / 3);
        if (!attitude_added[ai]) {
          attitude_added[ai] = true;
          problem.AddParameterBlock(a, 3);
          if (mode_ == CalibrationMode::kLeading) {
            problem.SetParameterBlockConstant(a);
          } else {
            ++free_attitudes;
          }
        }
        const CalibrationFrame& frame = heads_[h].frames[k];
        for (std::size_t i = 0; i < frame.stars.size(); ++i) {
          if (!inlier_[h][k][i]) continue;
          auto* cost = new ceres::AutoDiffCostFunction<HeadStarCost, 2, kN, 3, 3>(
              new HeadStarCost(cost_of(h, frame.stars[i])));
          ceres::LossFunction* loss = nullptr;
          if (options_.fit.loss == RobustLoss::kHuber) {
            loss = new ceres::HuberLoss(options_.fit.loss_scale_sigma);
          }
          if (options_.fit.loss == RobustLoss::kCauchy) {
            loss = new ceres::CauchyLoss(options_.fit.loss_scale_sigma);
          }
          problem.AddResidualBlock(cost, loss, q[h].data(), correction_[h].data(), a);
          ++residual_stars;
        }
      }
    }
    const int unknowns =
        free_params_ * static_cast<int>(heads_.size()) + 3 * free_corrections + 3 * free_attitudes;
    result_.degrees_of_freedom = 2 * residual_stars - unknowns;
    if (result_.degrees_of_freedom <= 0) {
      std::ostringstream m;
      m << "set calibration: " << residual_stars << " stars (" << 2 * residual_stars
        << " equations) are too few for " << unknowns << " unknowns (lenses, " << free_corrections
        << " installations, " << free_attitudes << " epoch attitudes)";
      throw InputError(m.str());
    }
  }

  void solve(ceres::Problem& problem) {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_SCHUR;
    so.max_num_iterations = 200;
    so.function_tolerance = 1e-14;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-14;
    so.num_threads = 1;
    if (options_.fit.max_solver_time_s > 0.0) {
      so.max_solver_time_in_seconds = options_.fit.max_solver_time_s;
    }
    struct Cancel : ceres::IterationCallback {
      const std::function<bool()>& cancelled;
      explicit Cancel(const std::function<bool()>& c) : cancelled(c) {}
      ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
        return cancelled && cancelled() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
      }
    } cancel(options_.fit.cancelled);
    if (options_.fit.cancelled) so.callbacks.push_back(&cancel);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (options_.fit.cancelled && options_.fit.cancelled()) {
      throw InputError("set calibration: cancelled");
    }
    result_.converged = summary.termination_type == ceres::CONVERGENCE;
    if (!summary.IsSolutionUsable()) {
      throw InputError("set calibration: the solver failed: " + summary.message);
    }
  }

  double residual2(std::size_t h, std::size_t k, std::size_t i) const {
    const std::array<double, kNs> zero{};
    double r[2] = {1e6, 1e6};
    cost_of(h, heads_[h].frames[k].stars[i])(zero.data(), correction_[h].data(),
                                             attitude_block(h, k), r);
    return r[0] * r[0] + r[1] * r[1];
  }

  // As multi_frame_fit.cpp: above outlier_sigma times the robust scale (median of chi2(2) is
  // 2 ln 2) of the inliers' residuals.
  int reject_outliers() {
    std::vector<double> inl;
    for (std::size_t h = 0; h < heads_.size(); ++h) {
      for (std::size_t k = 0; k < epochs(); ++k) {
        if (!used_[h][k]) continue;
        for (std::size_t i = 0; i < inlier_[h][k].size(); ++i) {
          if (inlier_[h][k][i]) inl.push_back(residual2(h, k, i));
        }
      }
    }
    std::nth_element(inl.begin(), inl.begin() + static_cast<long>(inl.size() / 2), inl.end());
    const double robust_scale = std::sqrt(inl[inl.size() / 2] / (2.0 * std::log(2.0)));
    const double threshold = options_.fit.outlier_sigma * std::max(robust_scale, 1.0);
    int changed = 0;
    for (std::size_t h = 0; h < heads_.size(); ++h) {
      for (std::size_t k = 0; k < epochs(); ++k) {
        if (!used_[h][k]) continue;
        for (std::size_t i = 0; i < inlier_[h][k].size(); ++i) {
          const bool in = std::sqrt(residual2(h, k, i)) <= threshold;
          if (inlier_[h][k][i] != in) {
            inlier_[h][k][i] = in;
            ++changed;
          }
        }
      }
    }
    return changed;
  }

  void statistics() {
    double sum_px2 = 0.0;
    int n_in = 0;
    result_.outliers_rejected = 0;
    result_.heads.resize(heads_.size());
    for (std::size_t h = 0; h < heads_.size(); ++h) {
      HeadSetHeadFit& hf = result_.heads[h];
      hf.id = heads_[h].id;
      hf.model = SensorModel(SensorModelType::kPhysical, heads_[h].initial.geometry(),
                             std::vector<double>(start_[h].begin(), start_[h].end()),
                             "set calibration: head " + heads_[h].id);
      hf.param_free = param_free_;
      hf.correction_rad = Eigen::Vector3d(correction_[h][0], correction_[h][1], correction_[h][2]);
      hf.base_from_head = heads_[h].nominal_base_from_head * matrix_of(correction_[h].data());
      hf.inlier = inlier_[h];
      for (std::size_t k = 0; k < epochs(); ++k) {
        if (!used_[h][k]) {
          std::fill(hf.inlier[k].begin(), hf.inlier[k].end(), false);
          continue;
        }
        double head_px2 = 0.0;
        for (std::size_t i = 0; i < inlier_[h][k].size(); ++i) {
          const double r2 = residual2(h, k, i);
          if (!inlier_[h][k][i]) {
            ++result_.outliers_rejected;
            continue;
          }
          const double sig = heads_[h].frames[k].stars[i].sigma_px;
          result_.chi_square += r2;
          head_px2 += r2 * sig * sig;
          ++hf.stars_used;
        }
        hf.rms_px += head_px2;
        sum_px2 += head_px2;
      }
      n_in += hf.stars_used;
      hf.rms_px = hf.stars_used > 0 ? std::sqrt(hf.rms_px / (2.0 * hf.stars_used)) : 0.0;
    }
    result_.stars_used = n_in;
    result_.rms_px = n_in > 0 ? std::sqrt(sum_px2 / (2.0 * n_in)) : 0.0;
    if (mode_ == CalibrationMode::kOptical) {
      for (std::size_t k = 0; k < epochs(); ++k) {
        if (result_.epoch_used[k]) result_.base_from_reference[k] = matrix_of(attitude_[k].data());
      }
    }
  }

  // ceres::Covariance of every head's model block (tangent space of its held parameters)
  // and of all free corrections, jointly; scaled by the reduced chi-square when above 1.
  void covariance(ceres::Problem& problem, std::vector<std::array<double, kNs>>& q) {
    const std::size_t nh = heads_.size();
    result_.correction_covariance =
        Eigen::MatrixXd::Zero(static_cast<long>(3 * nh), static_cast<long>(3 * nh));
    for (std::size_t h = 0; h < nh; ++h)
      result_.heads[h].covariance = Eigen::MatrixXd::Zero(kN, kN);
    if (!options_.fit.compute_covariance) return;
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;
    co.null_space_rank = 0;
    co.min_reciprocal_condition_number = 1e-14;
    co.num_threads = 1;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks;
    std::vector<std::size_t> free_c;
    for (std::size_t h = 0; h < nh; ++h) {
      if (free_params_ > 0) blocks.emplace_back(q[h].data(), q[h].data());
      if (!correction_held(h)) free_c.push_back(h);
    }
    for (std::size_t a = 0; a < free_c.size(); ++a) {
      for (std::size_t b = a; b < free_c.size(); ++b) {
        blocks.emplace_back(correction_[free_c[a]].data(), correction_[free_c[b]].data());
      }
    }
    result_.covariance_ok = cov.Compute(blocks, &problem);
    if (!result_.covariance_ok) {
      result_.warnings.push_back(
          "the set covariance is rank deficient: some lens or installation parameter is not "
          "observable from these data; hold parameters or add epochs");
      return;
    }
    const double inflation =
        std::max(1.0, result_.chi_square / std::max(1, result_.degrees_of_freedom));
    std::vector<int> free_index;
    for (int k = 0; k < kN; ++k) {
      if (param_free_[static_cast<std::size_t>(k)]) free_index.push_back(k);
    }
    const int nf = static_cast<int>(free_index.size());
    for (std::size_t h = 0; h < nh && nf > 0; ++h) {
      std::vector<double> t(static_cast<std::size_t>(nf * nf), 0.0);
      if (nf == kN) {
        cov.GetCovarianceBlock(q[h].data(), q[h].data(), t.data());
      } else {
        cov.GetCovarianceBlockInTangentSpace(q[h].data(), q[h].data(), t.data());
      }
      Eigen::MatrixXd& c = result_.heads[h].covariance;
      for (int a = 0; a < nf; ++a) {
        for (int b = 0; b < nf; ++b) {
          const auto ia = static_cast<std::size_t>(free_index[static_cast<std::size_t>(a)]);
          const auto ib = static_cast<std::size_t>(free_index[static_cast<std::size_t>(b)]);
          c(static_cast<long>(ia), static_cast<long>(ib)) =
              inflation * scale_[h][ia] * scale_[h][ib] * t[static_cast<std::size_t>(a * nf + b)];
        }
      }
    }
    for (std::size_t a = 0; a < free_c.size(); ++a) {
      for (std::size_t b = a; b < free_c.size(); ++b) {
        Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m;
        cov.GetCovarianceBlock(correction_[free_c[a]].data(), correction_[free_c[b]].data(),
                               m.data());
        const auto ra = static_cast<long>(3 * free_c[a]), rb = static_cast<long>(3 * free_c[b]);
        result_.correction_covariance.block<3, 3>(ra, rb) = inflation * m;
        result_.correction_covariance.block<3, 3>(rb, ra) = inflation * m.transpose();
      }
    }
  }

  std::span<const HeadSetHead> heads_;
  const HeadSetOptions& options_;
  CalibrationMode mode_;
  HeadSetFit result_;
  std::vector<bool> param_free_;
  std::vector<int> fixed_index_;
  int free_params_ = 0;
  std::vector<std::array<double, kNs>> start_, scale_;
  std::vector<std::array<double, 3>> correction_;
  std::vector<std::array<double, 3>> attitude_;  // optical: per epoch; leading: per head x epoch
  std::vector<std::vector<std::vector<bool>>> inlier_;  // head, epoch, star
  std::vector<std::vector<bool>> used_;                 // head, epoch
};

// head_from_centre_ray: the centre-ray frame in the head's own axes.
Eigen::Matrix3d head_from_centre_ray(const SensorModel& model) {
  const NominalGeometry& g = model.geometry();
  const double cx = g.centre_x_px(), cy = g.centre_y_px(), step = 0.1 * g.width_px;
  const auto c = model.pixel_to_base_direction({cx, cy});
  const auto xp = model.pixel_to_base_direction({cx + step, cy});
  const auto xm = model.pixel_to_base_direction({cx - step, cy});
  if (!c || !xp || !xm) throw InputError("centre-ray frame: the model has no centre ray");
  const Eigen::Vector3d ray = c->normalized();
  const Eigen::Vector3d x0 = *xp - *xm;
  const Eigen::Vector3d x = (x0 - x0.dot(ray) * ray).normalized();
  Eigen::Matrix3d f;
  f.col(0) = x;
  f.col(1) = ray.cross(x);
  f.col(2) = ray;
  return f;
}

Eigen::Vector3d rotation_vector_of(const Eigen::Matrix3d& r) {
  std::array<double, 3> aa{};
  ceres::RotationMatrixToAngleAxis(r.data(), aa.data());
  return {aa[0], aa[1], aa[2]};
}

double arcsec(double rad) {
  return rad_to_arcsec(rad);
}

}  // namespace

// The single-head statistics and calibration take the known attitude as the model's frame:
// made the head's, they apply to a mounted head.
CalibrationFrame frame_in_head(CalibrationFrame frame, const Eigen::Matrix3d& base_from_head) {
  if (frame.ned_from_base) frame.ned_from_base = *frame.ned_from_base * base_from_head;
  return frame;
}

SensorModel model_with_mounting(const SensorModel& model,
                                const Eigen::Matrix3d& nominal_base_from_head,
                                const Eigen::Matrix3d& base_from_head) {
  if (model.type() != SensorModelType::kPhysical)
    throw InputError(std::string("model_with_mounting: the model is ") + model.name() +
                     ", not physical");
  for (const Eigen::Matrix3d* m : {&nominal_base_from_head, &base_from_head}) {
    if (!m->allFinite() || (m->transpose() * *m - Eigen::Matrix3d::Identity()).norm() > 1e-9 ||
        m->determinant() < 0)
      throw InputError("model_with_mounting: an installation is not a proper rotation");
  }
  // Head directions d = M v_N of the nominal detector frame N (sensor_models.hpp:
  // d = (nu, mu, -1) / norm for v_N = (mu, nu, 1)), v_N = R(r) v_camera. The corrected head
  // direction C d = M (M^T C M R(r)) v_camera: the new rotation is M^T C M R(r).
  Eigen::Matrix3d m;
  m << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  const Eigen::Matrix3d c = nominal_base_from_head.transpose() * base_from_head;
  std::vector<double> p(model.params().begin(), model.params().end());
  const std::vector<int> rot = param_indices(SensorModelType::kPhysical, ParamGroup::kRotation);
  const double r_aa[3] = {p[static_cast<std::size_t>(rot[0])], p[static_cast<std::size_t>(rot[1])],
                          p[static_cast<std::size_t>(rot[2])]};
  const std::array<double, 3> aa = angle_axis_of(m.transpose() * c * m * matrix_of(r_aa));
  for (std::size_t k = 0; k < 3; ++k) p[static_cast<std::size_t>(rot[k])] = aa[k];
  return SensorModel(SensorModelType::kPhysical, model.geometry(), std::move(p),
                     "the set calibration's installation in the model");
}

HeadSetFit fit_head_set(std::span<const HeadSetHead> heads, const HeadSetOptions& options) {
  return HeadSetFitter(heads, options).fit();
}

Eigen::Matrix3d centre_ray_frame(const SensorModel& model, const Eigen::Matrix3d& base_from_head) {
  return base_from_head * head_from_centre_ray(model);
}

Eigen::Matrix3d relative_alignment(const HeadSetFit& fit, std::size_t a, std::size_t b) {
  const HeadSetHeadFit& ha = fit.heads.at(a);
  const HeadSetHeadFit& hb = fit.heads.at(b);
  return centre_ray_frame(ha.model, ha.base_from_head).transpose() *
         centre_ray_frame(hb.model, hb.base_from_head);
}

// Rel = E_a^T E_b with E_h = N_h R(c_h) Q_h; a small right perturbation eps_h of R(c_h)
// (= dc_h to first order in c_h: arcminutes, 1e-4 relative) gives Rel exp([e x]) with
// e = Q_b^T eps_b - Rel^T Q_a^T eps_a.
Eigen::Matrix3d relative_alignment_covariance(const HeadSetFit& fit, std::size_t a, std::size_t b) {
  const Eigen::Matrix3d rel = relative_alignment(fit, a, b);
  const Eigen::Matrix3d qa = head_from_centre_ray(fit.heads.at(a).model);
  const Eigen::Matrix3d qb = head_from_centre_ray(fit.heads.at(b).model);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(3, fit.correction_covariance.cols());
  j.block<3, 3>(0, static_cast<long>(3 * a)) += -rel.transpose() * qa.transpose();
  j.block<3, 3>(0, static_cast<long>(3 * b)) += qb.transpose();
  return j * fit.correction_covariance * j.transpose();
}

Eigen::Vector3d alignment_error_rad(const Eigen::Matrix3d& estimate, const Eigen::Matrix3d& truth) {
  return rotation_vector_of(truth.transpose() * estimate);
}

HeadSetRun run_head_set_calibration(std::span<const HeadSetHead> heads,
                                    const HeadSetRunOptions& options) {
  if (heads.empty()) throw InputError("set calibration: no heads given");
  HeadSetRun run;
  const std::size_t ne = heads.front().frames.size();
  for (std::size_t k = 0; k < ne; ++k) {
    (is_held_out(k, options.holdout_every) ? run.held_out : run.fitted).push_back(k);
  }
  // Per head: today's optical (or leading) calibration of that head alone, fitted epochs.
  std::vector<HeadSetHead> fitted_heads;
  for (const HeadSetHead& h : heads) {
    HeadSetHead fh = h;
    fh.frames.clear();
    for (std::size_t k : run.fitted) {
      if (k < h.frames.size()) fh.frames.push_back(h.frames[k]);
    }
    const bool leading = options.set.fit.mode == CalibrationMode::kLeading;
    CalibrationRunOptions ro;
    ro.fit = options.set.fit;
    ro.fit.initial = h.initial;
    // Leading: the head alone on a known base, its frames seen from its nominal
    // installation, the residual installation in the model's rotation (today's leading
    // calibration); the set fit carries it in the correction instead.
    std::vector<CalibrationFrame> usable;
    for (const CalibrationFrame& f : fh.frames) {
      if (static_cast<int>(f.stars.size()) >= options.set.fit.min_stars_per_frame) {
        usable.push_back(leading ? frame_in_head(f, h.nominal_base_from_head) : f);
      }
    }
    if (usable.empty()) throw InputError("set calibration: head " + h.id + " has no usable frame");
    run.per_head.push_back(run_calibration(usable, ro));
    // The joint fit starts from this head's own lens (its installation angles held at the
    // initial ones: the correction carries the installation).
    std::vector<double> p(run.per_head.back().fit.model.params().begin(),
                          run.per_head.back().fit.model.params().end());
    const auto init = h.initial.params();
    for (int k : param_indices(SensorModelType::kPhysical, ParamGroup::kRotation)) {
      p[static_cast<std::size_t>(k)] = init[static_cast<std::size_t>(k)];
    }
    if (leading) {
      for (int k : param_indices(SensorModelType::kPhysical, ParamGroup::kPrincipalPoint)) {
        p[static_cast<std::size_t>(k)] = init[static_cast<std::size_t>(k)];
      }
    }
    fh.initial = SensorModel(SensorModelType::kPhysical, h.initial.geometry(), p,
                             "set calibration: head " + h.id);
    fitted_heads.push_back(std::move(fh));
  }
  run.fit = fit_head_set(fitted_heads, options.set);
  // Per head statistics with the joint model: in-sample on the fitted epochs (inliers, with
  // the joint epoch attitude taken into the head), out-of-sample on the held-out epochs
  // (each frame's attitude from its own stars, as held_out_statistics).
  for (std::size_t h = 0; h < heads.size(); ++h) {
    const HeadSetHeadFit& hf = run.fit.heads[h];
    std::vector<StarComparison> all;
    for (std::size_t e = 0; e < run.fitted.size(); ++e) {
      const CalibrationFrame f = frame_in_head(fitted_heads[h].frames[e], hf.base_from_head);
      std::vector<std::size_t> use;
      for (std::size_t i = 0; i < hf.inlier[e].size(); ++i) {
        if (hf.inlier[e][i]) use.push_back(i);
      }
      if (use.empty()) continue;
      const Eigen::Matrix3d head_from_reference =
          hf.base_from_head.transpose() * run.fit.base_from_reference[e];
      const auto c = compare_frame(f, hf.model, head_from_reference, use);
      all.insert(all.end(), c.begin(), c.end());
    }
    run.in_sample.push_back(table1_statistics(all));
    std::vector<CalibrationFrame> held;
    for (std::size_t k : run.held_out) {
      if (static_cast<int>(heads[h].frames[k].stars.size()) >=
          options.set.fit.min_stars_per_frame) {
        held.push_back(frame_in_head(heads[h].frames[k], hf.base_from_head));
      }
    }
    if (held.empty()) {
      run.out_of_sample.emplace_back();
    } else {
      run.out_of_sample.emplace_back(held_out_statistics(held, hf.model));
    }
  }
  return run;
}

nlohmann::json head_set_record_json(const HeadSetRun& run,
                                    std::chrono::system_clock::time_point created,
                                    const std::string& software_version) {
  using nlohmann::json;
  const HeadSetFit& fit = run.fit;
  json doc;
  doc["format"] = "startrack-head-set-calibration-1";
  doc["created_utc"] = format_created_utc(created);
  doc["software_version"] = software_version;
  doc["mode"] = to_string(fit.mode);
  doc["reference_head"] = fit.heads.at(fit.reference_head).id;
  doc["fitted_epochs"] = run.fitted;
  doc["held_out_epochs"] = run.held_out;
  json heads = json::array();
  const std::vector<std::string> names = param_names(SensorModelType::kPhysical);
  for (std::size_t h = 0; h < fit.heads.size(); ++h) {
    const HeadSetHeadFit& hf = fit.heads[h];
    json jh;
    jh["id"] = hf.id;
    jh["model"] = hf.model.name();
    jh["geometry"] = {{"width_px", hf.model.geometry().width_px},
                      {"height_px", hf.model.geometry().height_px},
                      {"focal_length_px", hf.model.geometry().focal_length_px}};
    json params = json::object();
    for (std::size_t k = 0; k < names.size(); ++k) params[names[k]] = hf.model.params()[k];
    jh["params"] = params;
    jh["param_free"] = hf.param_free;
    json cov = json::array();
    for (long r = 0; r < hf.covariance.rows(); ++r) {
      json row = json::array();
      for (long c = 0; c < hf.covariance.cols(); ++c) row.push_back(hf.covariance(r, c));
      cov.push_back(row);
    }
    jh["covariance"] = cov;
    json rows = json::array();
    for (int r = 0; r < 3; ++r) {
      rows.push_back({hf.base_from_head(r, 0), hf.base_from_head(r, 1), hf.base_from_head(r, 2)});
    }
    jh["base_from_head"] = rows;
    jh["mounting_correction_arcsec"] = {arcsec(hf.correction_rad.x()),
                                        arcsec(hf.correction_rad.y()),
                                        arcsec(hf.correction_rad.z())};
    jh["stars_used"] = hf.stars_used;
    jh["rms_px"] = hf.rms_px;
    jh["in_sample"] = to_json(run.in_sample.at(h), "in-sample");
    if (run.out_of_sample.at(h))
      jh["out_of_sample"] = to_json(*run.out_of_sample[h], "out-of-sample");
    const CalibrationRun& own = run.per_head.at(h);
    jh["own_calibration"] = {{"rms_px", own.fit.rms_px},
                             {"stars_used", own.fit.stars_used},
                             {"chi_square", own.fit.chi_square},
                             {"degrees_of_freedom", own.fit.degrees_of_freedom}};
    heads.push_back(jh);
  }
  doc["heads"] = heads;
  json rel = json::array();
  for (std::size_t b = 0; b < fit.heads.size(); ++b) {
    if (b == fit.reference_head) continue;
    const Eigen::Matrix3d r = relative_alignment(fit, fit.reference_head, b);
    const Eigen::Vector3d v = rotation_vector_of(r);
    const Eigen::Vector3d s = relative_alignment_covariance(fit, fit.reference_head, b)
                                  .diagonal()
                                  .cwiseMax(0.0)
                                  .cwiseSqrt();
    json rows = json::array();
    for (int i = 0; i < 3; ++i) rows.push_back({r(i, 0), r(i, 1), r(i, 2)});
    rel.push_back(
        {{"head", fit.heads[b].id},
         {"to", fit.heads[fit.reference_head].id},
         {"reference_ray_from_head_ray", rows},
         {"rotation_vector_deg", {rad_to_deg(v.x()), rad_to_deg(v.y()), rad_to_deg(v.z())}},
         {"sigma_arcsec", {arcsec(s.x()), arcsec(s.y()), arcsec(s.z())}}});
  }
  doc["relative_alignment"] = rel;
  doc["joint"] = {{"stars_used", fit.stars_used},
                  {"rms_px", fit.rms_px},
                  {"chi_square", fit.chi_square},
                  {"degrees_of_freedom", fit.degrees_of_freedom},
                  {"outliers_rejected", fit.outliers_rejected},
                  {"covariance_ok", fit.covariance_ok},
                  {"converged", fit.converged}};
  doc["warnings"] = fit.warnings;
  doc["id"] = calibration_content_id(doc);
  return doc;
}

HeadSetRecord head_set_record_from_json(const nlohmann::json& j, const std::string& source) {
  const auto fail = [&](const std::string& what) {
    throw InputError("set calibration record " + source + ": " + what);
  };
  HeadSetRecord r;
  try {
    if (!j.is_object() || j.value("format", "") != "startrack-head-set-calibration-1") {
      fail("not a head-set calibration record (format startrack-head-set-calibration-1)");
    }
    r.id = j.at("id").get<std::string>();
    if (calibration_content_id(j) != r.id) {
      fail("its id " + r.id + " does not match its content (" + calibration_content_id(j) +
           "): the file was edited or damaged after it was written");
    }
    r.mode = j.at("mode").get<std::string>();
    r.reference_head = j.at("reference_head").get<std::string>();
    const std::vector<std::string> names = param_names(SensorModelType::kPhysical);
    for (const auto& jh : j.at("heads")) {
      HeadSetRecordHead h;
      h.id = jh.at("id").get<std::string>();
      for (const HeadSetRecordHead& other : r.heads) {
        if (other.id == h.id) fail("two heads with the id \"" + h.id + "\"");
      }
      const std::string where = "head " + h.id;
      if (jh.at("model").get<std::string>() != "physical") fail(where + ": model is not physical");
      std::vector<double> p;
      for (const std::string& n : names) {
        if (!jh.at("params").contains(n)) fail(where + ": parameter " + n + " missing");
        p.push_back(jh["params"][n].get<double>());
      }
      const auto& g = jh.at("geometry");
      NominalGeometry geometry;
      geometry.width_px = g.at("width_px").get<int>();
      geometry.height_px = g.at("height_px").get<int>();
      geometry.focal_length_px = g.at("focal_length_px").get<double>();
      h.model = SensorModel(SensorModelType::kPhysical, geometry, p, source + ": " + where);
      for (std::size_t a = 0; a < 3; ++a) {
        for (std::size_t b = 0; b < 3; ++b) {
          h.base_from_head(static_cast<long>(a), static_cast<long>(b)) =
              jh.at("base_from_head").at(a).at(b).get<double>();
        }
      }
      const Eigen::Matrix3d& m = h.base_from_head;
      if (!m.allFinite() || (m.transpose() * m - Eigen::Matrix3d::Identity()).norm() > 1e-9 ||
          m.determinant() < 0) {
        fail(where + ": base_from_head is not a proper rotation");
      }
      r.heads.push_back(std::move(h));
    }
    if (r.heads.empty()) fail("no heads");
    if (std::none_of(r.heads.begin(), r.heads.end(),
                     [&](const HeadSetRecordHead& h) { return h.id == r.reference_head; })) {
      fail("the reference head \"" + r.reference_head + "\" is not one of its heads");
    }
  } catch (const nlohmann::json::exception& e) {
    fail(e.what());
  }
  return r;
}

}  // namespace startrack::calib
