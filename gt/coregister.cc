#include "gt/coregister.h"

#include <cmath>
#include <optional>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>

#include "core/error.h"
#include "core/lens_impl.h"
#include "gt/rpc_tie_points.h"
#include "gt/tie_points.h"

namespace dimkit::gt {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Intrinsics block: fx, fy, cx, cy, k1, k2, p1, p2, k3.
enum { kFx, kFy, kCx, kCy, kK1, kK2, kP1, kP2, kK3, kIntrinsics };

// Reprojection residual / su of a ground point (local coordinates: world - origin).
// `lens`: null for OpenCV's model held in K, else the camera's own lens (held fixed; K's first
// four entries are its fx, fy, cx, cy).
struct ReprojectionError {
  ReprojectionError(double u, double v, double su, const Lens* lens = nullptr) : u_(u), v_(v), su_(su), lens_(lens) {}
  template <typename T>
  bool operator()(const T* aa, const T* centre, const T* K, const T* X, T* r) const {
    T d[3] = {X[0] - centre[0], X[1] - centre[1], X[2] - centre[2]};
    T x[3];
    ceres::AngleAxisRotatePoint(aa, d, x);
    const T a = x[0] / x[2], b = x[1] / x[2];
    if (lens_) {
      T u, v;
      if (!lens_impl::LensProject(*lens_, K, a, b, &u, &v)) return false;
      r[0] = (u - T(u_)) / T(su_);
      r[1] = (v - T(v_)) / T(su_);
      return true;
    }
    const T r2 = a * a + b * b;
    const T radial = T(1) + r2 * (K[kK1] + r2 * (K[kK2] + r2 * K[kK3]));
    const T ad = a * radial + T(2) * K[kP1] * a * b + K[kP2] * (r2 + T(2) * a * a);
    const T bd = b * radial + K[kP1] * (r2 + T(2) * b * b) + T(2) * K[kP2] * a * b;
    r[0] = (K[kFx] * ad + K[kCx] - T(u_)) / T(su_);
    r[1] = (K[kFy] * bd + K[kCy] - T(v_)) / T(su_);
    return true;
  }
  double u_, v_, su_;
  const Lens* lens_;
};

// Prior on a parameter block: (p - p0) / sigma.
struct Prior {
  Prior(const double* p0, int n, double sigma) : p0_(p0, p0 + n), sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* p, T* r) const {
    for (size_t i = 0; i < p0_.size(); ++i) r[i] = (p[i] - T(p0_[i])) / T(sigma_);
    return true;
  }
  std::vector<double> p0_;
  double sigma_;
};

struct SoftGround {
  SoftGround(const Eigen::Vector3d& x0, const Eigen::Vector3d& s) : x0_(x0), s_(s) {}
  template <typename T>
  bool operator()(const T* X, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = (X[k] - T(x0_[k])) / T(s_[k]);
    return true;
  }
  Eigen::Vector3d x0_, s_;
};

struct PoseBlock {
  double aa[3];
  double centre[3];
};

void Project(const PoseBlock& p, const double* K, const Lens* lens, const Eigen::Vector3d& X, double* u, double* v) {
  ReprojectionError f(0, 0, 1, lens);
  double r[2] = {NAN, NAN};
  if (!f(p.aa, p.centre, K, X.data(), r)) r[0] = r[1] = NAN;
  *u = r[0];
  *v = r[1];
}

PinholeCamera ToCamera(const PinholeCamera& like, const PoseBlock& p, const double* K,
                       const Eigen::Vector3d& origin) {
  Eigen::Matrix3d R;
  double Rm[9];
  ceres::AngleAxisToRotationMatrix(p.aa, Rm);  // column-major
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) R(r, c) = Rm[c * 3 + r];
  const Eigen::Vector3d C = Eigen::Vector3d(p.centre[0], p.centre[1], p.centre[2]) + origin;
  if (!like.lens().IsOpenCv())
    return PinholeCamera::WithLens(like.Width(), like.Height(), K[kFx], K[kFy], K[kCx], K[kCy], like.lens(), R, C);
  OpenCvDistortion d{K[kK1], K[kK2], K[kP1], K[kP2], K[kK3]};
  return PinholeCamera(like.Width(), like.Height(), K[kFx], K[kFy], K[kCx], K[kCy], d, R, C);
}

PoseBlock FromCamera(const PinholeCamera& c, const Eigen::Vector3d& origin) {
  PoseBlock p;
  double Rm[9];
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) Rm[col * 3 + row] = c.rotation()(row, col);
  ceres::RotationMatrixToAngleAxis(Rm, p.aa);
  const Eigen::Vector3d C = c.center() - origin;
  p.centre[0] = C.x(); p.centre[1] = C.y(); p.centre[2] = C.z();
  return p;
}

using PixelObservations = std::vector<std::pair<const PinholeCamera*, Eigen::Vector2d>>;

// Gauss-Newton on the pixel residuals of `obs` over N parameters, world(x) giving the point: the
// maximum-likelihood estimate under equal pixel noise (numeric Jacobian: the cameras' distortion
// models differ). False when the point leaves a camera's view.
template <int N, class World>
bool RefineOnPixels(const PixelObservations& obs, Eigen::Matrix<double, N, 1>* x, World world) {
  using Vec = Eigen::Matrix<double, N, 1>;
  auto residuals = [&](const Vec& p, Eigen::VectorXd* r) {
    r->resize(2 * obs.size());
    const Eigen::Vector3d X = world(p);
    for (size_t i = 0; i < obs.size(); ++i) {
      Eigen::Vector3d uvd;
      if (!obs[i].first->Project(X, &uvd)) return false;
      (*r)[2 * i] = uvd.x() - obs[i].second.x();
      (*r)[2 * i + 1] = uvd.y() - obs[i].second.y();
    }
    return true;
  };
  Eigen::VectorXd r, rp;
  for (int it = 0; it < 10; ++it) {
    if (!residuals(*x, &r)) return false;
    Eigen::MatrixXd J(r.size(), N);
    for (int k = 0; k < N; ++k) {
      Vec q = *x;
      q[k] += 1e-4;
      if (!residuals(q, &rp)) return false;
      J.col(k) = (rp - r) / 1e-4;
    }
    const Vec step = J.colPivHouseholderQr().solve(-r);
    *x += step;
    if (step.norm() < 1e-7) break;
  }
  return true;
}

// Multi-view triangulation: linear (DLT, local coordinates), then refined on the pixel residuals
// (the DLT minimises an algebraic error).
bool Triangulate(const PixelObservations& obs, const Eigen::Vector3d& origin, Eigen::Vector3d* X) {
  if (obs.size() < 2) return false;
  Eigen::MatrixXd A(2 * obs.size(), 4);
  for (size_t i = 0; i < obs.size(); ++i) {
    const PinholeCamera& c = *obs[i].first;
    const Eigen::Vector2d ab = c.Undistort({(obs[i].second.x() - c.cx()) / c.fx(), (obs[i].second.y() - c.cy()) / c.fy()});
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = c.rotation();
    P.col(3) = -c.rotation() * (c.center() - origin);
    A.row(2 * i) = ab.x() * P.row(2) - P.row(0);
    A.row(2 * i + 1) = ab.y() * P.row(2) - P.row(1);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h[3]) < 1e-12) return false;
  Eigen::Vector3d local = h.head<3>() / h[3];
  if (!RefineOnPixels<3>(obs, &local, [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(p + origin); })) return false;
  *X = local + origin;
  return true;
}

// The least-squares point on the horizontal plane z = height (world), from *X as a start.
bool TriangulateAtHeight(const PixelObservations& obs, double height, Eigen::Vector3d* X) {
  Eigen::Vector2d xy = X->head<2>();
  if (!RefineOnPixels<2>(obs, &xy, [&](const Eigen::Vector2d& p) { return Eigen::Vector3d(p.x(), p.y(), height); })) return false;
  *X = {xy.x(), xy.y(), height};
  return true;
}

}  // namespace

void CoregisterOptions::Check() const {
  static const std::set<std::string> kNames = {"f", "cx", "cy", "k1", "k2", "k3", "p1", "p2"};
  for (const auto& n : frozen_intrinsics)
    DIMKIT_REQUIRE(kNames.count(n), "--freeze: unknown intrinsic '", n, "' (expected f, cx, cy, k1, k2, k3, p1, p2)");
  DIMKIT_REQUIRE(default_ground_sigma_m > 0, "--ground-sigma: expected a positive number");
  DIMKIT_REQUIRE(prior_rotation_deg > 0 && prior_position_m > 0, "--prior-rotation/--prior-position: expected positive numbers");
  DIMKIT_REQUIRE(flag_sigma > 0, "--flag-sigma: expected a positive number");
  DIMKIT_REQUIRE(min_observations >= 3, "--min-observations: at least 3 GCP observations fix a pose");
  DIMKIT_REQUIRE(max_iterations > 0, "--max-iterations: expected a positive number");
  DIMKIT_REQUIRE(tie_features >= 100, "--tie-features: expected at least 100");
  DIMKIT_REQUIRE(tie_sigma_px > 0 && tie_huber_px > 0 && tie_reject_px > 0, "tie point sigmas must be positive");
}

double ObservationResidual::Before() const { return std::hypot(du_before, dv_before); }
double ObservationResidual::After() const { return std::hypot(du_after, dv_after); }

std::vector<std::unique_ptr<Camera>> Coregister(
    const Scene& scene, const std::vector<const Camera*>& cams, const std::vector<GroundPoint>& ground,
    const std::vector<GcpObservation>& observations, const CoregisterOptions& o, CoregisterReport* rep,
    const std::vector<const Image8*>& grey, const Terrain* terrain) {
  o.Check();
  DIMKIT_CHECK(!o.tie_points || grey.size() == cams.size());
  DIMKIT_CHECK(cams.size() == scene.images.size());
  std::map<std::string, const GroundPoint*> by_id;
  for (const auto& g : ground) by_id[g.id] = &g;
  for (const auto& ob : observations) {
    DIMKIT_REQUIRE(by_id.count(ob.id), scene.gcp_observations, ": observation of GCP '", ob.id,
                   "' (image ", ob.image, ") has no ground coordinates in ", scene.gcp_ground);
    DIMKIT_REQUIRE(scene.FindImage(ob.image) >= 0, scene.gcp_observations, ": observation of GCP '",
                   ob.id, "' names image '", ob.image, "', which the scene does not have");
  }
  if (ground.empty()) {
    bool all_rpc = o.tie_points;
    for (const Camera* c : cams) all_rpc &= dynamic_cast<const RpcCamera*>(c) != nullptr;
    DIMKIT_REQUIRE(all_rpc, scene.source_path, ": no GCP: only RPC images with --tie-points can be oriented "
                   "without ground control (relative to one of them); pinhole blocks need GCPs");
  }
  CoregisterReport report;
  // Local origin: the centroid of the ground points (large projected coordinates otherwise cost
  // the solver digits).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const auto& g : ground) origin += Eigen::Vector3d(g.x, g.y, g.z) / static_cast<double>(ground.size());
  const size_t n = scene.images.size();
  std::vector<std::unique_ptr<Camera>> out(n);

  // Tie tracks (optional), found before deciding which images can be adjusted: an image with
  // few GCPs stays tied to its neighbours through them.
  std::vector<Track> tracks;
  std::vector<int> tie_count(scene.images.size(), 0);
  if (o.tie_points) {
    std::vector<bool> pinhole(cams.size());
    for (size_t i = 0; i < cams.size(); ++i) pinhole[i] = dynamic_cast<const PinholeCamera*>(cams[i]) != nullptr;
    TieTrackOptions to;
    to.features = o.tie_features;
    tracks = TieTracks(grey, pinhole, to);
    for (const Track& t : tracks)
      for (const auto& ob : t) ++tie_count[ob.image];
  }
  // RPC images on tie points: their biases solved together (with their GCPs when there are).
  std::optional<RpcTieResult> rpc_ties;
  if (o.tie_points) {
    std::vector<const RpcCamera*> rpcs(n, nullptr);
    std::vector<bool> use(n, false);
    std::vector<std::string> ids(n);
    int count = 0;
    for (size_t i = 0; i < n; ++i) {
      ids[i] = scene.images[i].id;
      rpcs[i] = dynamic_cast<const RpcCamera*>(cams[i]);
      use[i] = rpcs[i] != nullptr;
      count += use[i];
    }
    if (count > 0) {
      std::vector<RpcGcpObservation> gobs;
      for (const auto& ob : observations) {
        const int i = scene.FindImage(ob.image);
        const GroundPoint& g = *by_id[ob.id];
        if (rpcs[size_t(i)] && g.role == GroundPoint::Role::kGcp) gobs.push_back({size_t(i), {g.x, g.y, g.z}, ob.u, ob.v, ob.su});
      }
      TieTrackOptions to;
      to.features = o.tie_features;
      to.ransac_px = 1.5;  // RPC pairs: the fundamental matrix holds to about a pixel over a crop
      RpcTieOptions ro;
      ro.affine = o.rpc_affine;
      ro.sigma_px = o.tie_sigma_px;
      ro.huber_px = o.tie_huber_px;
      ro.reject_px = o.tie_reject_px;
      ro.max_iterations = o.max_iterations;
      ro.terrain = terrain;
      if (!o.fixed_image.empty()) {
        ro.fixed = scene.FindImage(o.fixed_image);
        DIMKIT_REQUIRE(ro.fixed >= 0 && rpcs[size_t(ro.fixed)], "--fixed: '", o.fixed_image,
                       "' is not an RPC image of ", scene.source_path);
      }
      rpc_ties = AdjustRpcOnTiePoints(rpcs, ids, TieTracks(grey, use, to), gobs, ro);
    }
  }
  // Pinhole images with enough GCP observations are adjusted; RPC images get a bias.
  std::vector<PoseBlock> poses(n), poses0(n);
  std::vector<std::array<double, kIntrinsics>> intr(n);
  std::vector<int> group(n, -1);
  std::vector<std::array<double, kIntrinsics>> groups;
  std::vector<bool> adjust(n, false);
  std::vector<ImageReport> images(n);
  // The camera's own lens where it is not OpenCV's five coefficients (held fixed), else null.
  std::vector<const Lens*> lens_of(n, nullptr);
  std::vector<bool> group_has_lens;
  for (size_t i = 0; i < n; ++i) {
    images[i].id = scene.images[i].id;
    for (const auto& ob : observations)
      if (ob.image == images[i].id && by_id[ob.id]->role == GroundPoint::Role::kGcp) ++images[i].observations;
    const auto* p = dynamic_cast<const PinholeCamera*>(cams[i]);
    if (!p) continue;
    const OpenCvDistortion d = p->distortion();
    intr[i] = {p->fx(), p->fy(), p->cx(), p->cy(), d.k1, d.k2, d.p1, d.p2, d.k3};
    if (!p->lens().IsOpenCv()) {
      lens_of[i] = &p->lens();
      // --refine-intrinsics adjusts OpenCV's coefficients; another model's own are held, so
      // it runs only with all of them frozen (then f, cx, cy alone move).
      if (o.refine_intrinsics)
        for (const char* k : {"k1", "k2", "k3", "p1", "p2"})
          DIMKIT_REQUIRE(o.frozen_intrinsics.count(k), "--refine-intrinsics: image '", scene.images[i].id, "' has a ",
                         LensModelName(p->lens().model),
                         " lens, whose coefficients are held as they are: add k1,k2,k3,p1,p2 to --freeze to refine "
                         "f, cx and cy alone, or leave out --refine-intrinsics");
    }
    // Cameras share intrinsics (and a refined block) when they are equal; a camera with its own
    // lens model keeps its own block.
    for (size_t gi = 0; gi < groups.size() && group[i] < 0 && !lens_of[i]; ++gi)
      if (groups[gi] == intr[i] && !group_has_lens[gi]) group[i] = static_cast<int>(gi);
    if (group[i] < 0) {
      group[i] = static_cast<int>(groups.size());
      groups.push_back(intr[i]);
      group_has_lens.push_back(lens_of[i] != nullptr);
    }
    poses[i] = poses0[i] = FromCamera(*p, origin);
    if (images[i].observations < o.min_observations && tie_count[i] < 20) {
      images[i].note = StrCat("left unadjusted: ", images[i].observations, " GCP observation(s), at least ",
                              o.min_observations, " needed", o.tie_points ? ", and fewer than 20 tie observations" : " and no tie points");
      continue;
    }
    if (images[i].observations < o.min_observations)
      images[i].note = StrCat("adjusted through ", tie_count[i], " tie observations (", images[i].observations, " GCP observations)");
    adjust[i] = true;
  }

  // Residuals before, and solvePnP initialisation for poses far off.
  auto residual = [&](size_t i, const GcpObservation& ob, const std::vector<PoseBlock>& ps,
                      const double* K, const Eigen::Vector3d& X, double* du, double* dv) {
    double u, v;
    Project(ps[i], K, lens_of[i], X - origin, &u, &v);
    *du = u - ob.u;
    *dv = v - ob.v;
  };
  for (size_t i = 0; i < n; ++i) {
    if (!adjust[i]) continue;
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    double sum2 = 0;
    int m = 0;
    for (const auto& ob : observations) {
      if (ob.image != images[i].id || by_id[ob.id]->role != GroundPoint::Role::kGcp) continue;
      const GroundPoint& g = *by_id[ob.id];
      double du, dv;
      residual(i, ob, poses, intr[i].data(), {g.x, g.y, g.z}, &du, &dv);
      sum2 += du * du + dv * dv;
      ++m;
      obj.emplace_back(g.x - origin.x(), g.y - origin.y(), g.z - origin.z());
      img.emplace_back(ob.u, ob.v);
    }
    if (std::sqrt(sum2 / m) > o.pnp_init_px && obj.size() >= 4) {
      cv::Mat K = (cv::Mat_<double>(3, 3) << intr[i][kFx], 0, intr[i][kCx], 0, intr[i][kFy], intr[i][kCy], 0, 0, 1);
      cv::Mat dist = (cv::Mat_<double>(1, 5) << intr[i][kK1], intr[i][kK2], intr[i][kP1], intr[i][kP2], intr[i][kK3]);
      if (lens_of[i]) {
        // OpenCV cannot hold this lens: solve on the undistorted rays, with K = I.
        const auto* p = dynamic_cast<const PinholeCamera*>(cams[i]);
        for (cv::Point2d& q : img) {
          const Eigen::Vector2d ab = p->Undistort({(q.x - p->cx()) / p->fx(), (q.y - p->cy()) / p->fy()});
          q = {ab.x(), ab.y()};
        }
        K = cv::Mat::eye(3, 3, CV_64F);
        dist = cv::Mat::zeros(1, 5, CV_64F);
      }
      cv::Mat rvec, tvec;
      if (cv::solvePnP(obj, img, K, dist, rvec, tvec, false, cv::SOLVEPNP_SQPNP)) {
        cv::Mat Rcv;
        cv::Rodrigues(rvec, Rcv);
        Eigen::Matrix3d R;
        cv::cv2eigen(Rcv, R);
        Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
        const Eigen::Vector3d C = -R.transpose() * t;
        for (int k = 0; k < 3; ++k) { poses[i].aa[k] = rvec.at<double>(k); poses[i].centre[k] = C[k]; }
        images[i].note = "pose initialised by solvePnP (the given one was far off)";
      }
    }
  }

  std::vector<Eigen::Vector3d> ground_local(ground.size());
  std::map<std::string, size_t> ground_index;
  for (size_t k = 0; k < ground.size(); ++k) {
    ground_local[k] = Eigen::Vector3d(ground[k].x, ground[k].y, ground[k].z) - origin;
    ground_index[ground[k].id] = k;
  }
  std::vector<bool> flagged(observations.size(), false);
  std::vector<Eigen::Vector3d> tie_points3;
  std::vector<std::vector<uint8_t>> tie_keep;
  ceres::Solver::Summary summary;
  for (int pass = 0; pass < (o.reject_flagged ? 2 : 1); ++pass) {
    ceres::Problem problem;
    std::vector<std::array<double, kIntrinsics>> gblocks = groups;
    std::vector<Eigen::Vector3d> X = ground_local;
    std::vector<bool> used_group(groups.size(), false);
    std::vector<bool> used_point(ground.size(), false);
    int residuals = 0;
    for (size_t k = 0; k < observations.size(); ++k) {
      const GcpObservation& ob = observations[k];
      const GroundPoint& g = *by_id[ob.id];
      if (g.role == GroundPoint::Role::kCheck || flagged[k]) continue;
      const size_t i = static_cast<size_t>(scene.FindImage(ob.image));
      if (!adjust[i]) continue;
      const size_t gi = ground_index[ob.id];
      // The detection pass (pass 0 of two) fits with a Cauchy loss so that one bad click cannot
      // drag the pose and push good observations past the flag threshold; the final pass is
      // plain least squares without the flagged ones, which the report lists in full.
      ceres::LossFunction* loss = (o.reject_flagged && pass == 0) ? new ceres::CauchyLoss(o.flag_sigma) : nullptr;
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ReprojectionError, 2, 3, 3, kIntrinsics, 3>(new ReprojectionError(ob.u, ob.v, ob.su, lens_of[i])),
          loss, poses[i].aa, poses[i].centre, gblocks[group[i]].data(), X[gi].data());
      used_group[group[i]] = true;
      used_point[gi] = true;
      ++residuals;
    }
    // Tie tracks: triangulated once from the initial cameras (pass 0), free points with a
    // Huber loss; pass 1 drops tie observations beyond tie_reject_px.
    if (pass == 0 && !tracks.empty()) {
      tie_points3.clear();
      tie_keep.clear();
      for (const Track& t : tracks) {
        PixelObservations obs2;
        std::vector<PinholeCamera> tmp;
        tmp.reserve(t.size());
        for (const auto& ob : t) {
          const auto* p = dynamic_cast<const PinholeCamera*>(cams[ob.image]);
          tmp.push_back(ToCamera(*p, poses[ob.image], intr[ob.image].data(), origin));
        }
        for (size_t k = 0; k < t.size(); ++k) obs2.emplace_back(&tmp[k], Eigen::Vector2d(t[k].u, t[k].v));
        Eigen::Vector3d X;
        const bool ok = Triangulate(obs2, origin, &X);
        tie_points3.push_back(ok ? Eigen::Vector3d(X - origin) : Eigen::Vector3d::Zero());
        tie_keep.emplace_back(t.size(), ok ? 1 : 0);
      }
    }
    for (size_t k = 0; k < tracks.size(); ++k) {
      int used_obs = 0;
      for (size_t j = 0; j < tracks[k].size(); ++j) used_obs += tie_keep[k][j] && adjust[tracks[k][j].image];
      if (used_obs < 2) continue;
      for (size_t j = 0; j < tracks[k].size(); ++j) {
        const TieObservation& ob = tracks[k][j];
        if (!tie_keep[k][j] || !adjust[ob.image]) continue;
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<ReprojectionError, 2, 3, 3, kIntrinsics, 3>(new ReprojectionError(ob.u, ob.v, o.tie_sigma_px, lens_of[ob.image])),
            new ceres::HuberLoss(o.tie_huber_px / o.tie_sigma_px), poses[ob.image].aa, poses[ob.image].centre,
            gblocks[group[ob.image]].data(), tie_points3[k].data());
        used_group[group[ob.image]] = true;
        ++residuals;
      }
    }
    if (residuals == 0) break;
    for (size_t i = 0; i < n; ++i) {
      if (!adjust[i]) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Prior, 3, 3>(new Prior(poses0[i].aa, 3, o.prior_rotation_deg * kDeg)),
                               nullptr, poses[i].aa);
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Prior, 3, 3>(new Prior(poses0[i].centre, 3, o.prior_position_m)),
                               nullptr, poses[i].centre);
    }
    for (size_t gi = 0; gi < groups.size(); ++gi) {
      if (!used_group[gi]) continue;
      if (!o.refine_intrinsics) {
        problem.SetParameterBlockConstant(gblocks[gi].data());
        continue;
      }
      std::vector<int> frozen;
      const std::pair<const char*, std::vector<int>> names[] = {
          {"f", {kFx, kFy}}, {"cx", {kCx}}, {"cy", {kCy}}, {"k1", {kK1}}, {"k2", {kK2}},
          {"k3", {kK3}}, {"p1", {kP1}}, {"p2", {kP2}}};
      for (const auto& [name, idx] : names)
        if (o.frozen_intrinsics.count(name)) frozen.insert(frozen.end(), idx.begin(), idx.end());
      if (static_cast<int>(frozen.size()) == kIntrinsics) problem.SetParameterBlockConstant(gblocks[gi].data());
      else if (!frozen.empty()) problem.SetManifold(gblocks[gi].data(), new ceres::SubsetManifold(kIntrinsics, frozen));
    }
    for (size_t gk = 0; gk < ground.size(); ++gk) {
      if (!used_point[gk]) continue;
      if (o.fixed_ground) {
        problem.SetParameterBlockConstant(X[gk].data());
        continue;
      }
      const GroundPoint& g = ground[gk];
      const Eigen::Vector3d s(g.sx.value_or(o.default_ground_sigma_m), g.sy.value_or(o.default_ground_sigma_m),
                              g.sz.value_or(o.default_ground_sigma_m));
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SoftGround, 3, 3>(new SoftGround(ground_local[gk], s)),
                               nullptr, X[gk].data());
    }
    ceres::Solver::Options so;
    so.linear_solver_type = (o.fixed_ground && tracks.empty()) ? ceres::DENSE_QR : ceres::DENSE_SCHUR;
    so.max_num_iterations = o.max_iterations;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    so.num_threads = 2;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable() || summary.termination_type == ceres::FAILURE)
      throw Error(StrCat("coregister: the adjustment did not converge; cameras not written.\n", summary.FullReport()));
    groups = gblocks;
    // Flag after this pass: |d| > flag_sigma x su, over the observations of adjusted images.
    for (size_t k = 0; k < observations.size(); ++k) {
      const GcpObservation& ob = observations[k];
      const size_t i = static_cast<size_t>(scene.FindImage(ob.image));
      if (!adjust[i] || by_id[ob.id]->role == GroundPoint::Role::kCheck) continue;
      double du, dv;
      const GroundPoint& g = *by_id[ob.id];
      residual(i, ob, poses, groups[group[i]].data(), {g.x, g.y, g.z}, &du, &dv);
      if (pass == 0) flagged[k] = std::hypot(du, dv) > o.flag_sigma * std::sqrt(2.0) * ob.su;
    }
    // An image most of whose GCP observations are flagged has a broken GCP file (swapped ids,
    // another image's clicks), not a few bad clicks: keep its given camera and say so, rather
    // than adjusting it on whatever remnant happens to agree.
    if (pass == 0)
      for (size_t i = 0; i < n; ++i) {
        if (!adjust[i]) continue;
        int total = 0, bad = 0;
        for (size_t k = 0; k < observations.size(); ++k) {
          if (observations[k].image != images[i].id || by_id[observations[k].id]->role == GroundPoint::Role::kCheck) continue;
          ++total;
          bad += flagged[k];
        }
        if (total >= 6 && 2 * bad > total) {  // with fewer, one bad click can drag others out
          adjust[i] = false;
          poses[i] = poses0[i];
          images[i].note = StrCat("left unadjusted: ", bad, " of ", total,
                                  " GCP observations disagree with the others (check the image ids in ",
                                  scene.gcp_observations, ")");
        }
      }
    if (pass == 0)
      for (size_t k = 0; k < tracks.size(); ++k)
        for (size_t j = 0; j < tracks[k].size(); ++j) {
          const TieObservation& ob = tracks[k][j];
          if (!tie_keep[k][j] || !adjust[ob.image]) continue;
          double u, v;
          Project(poses[ob.image], groups[group[ob.image]].data(), lens_of[ob.image], tie_points3[k], &u, &v);
          if (std::hypot(u - ob.u, v - ob.v) > o.tie_reject_px) { tie_keep[k][j] = 0; ++report.tie_rejected; }
        }
  }
  {
    double s2 = 0;
    int m = 0;
    for (size_t k = 0; k < tracks.size(); ++k) {
      int kept = 0;
      for (size_t j = 0; j < tracks[k].size(); ++j) kept += tie_keep[k][j] && adjust[tracks[k][j].image];
      if (kept < 2) continue;  // not in the adjustment
      for (size_t j = 0; j < tracks[k].size(); ++j) {
        const TieObservation& ob = tracks[k][j];
        if (!tie_keep[k][j] || !adjust[ob.image]) continue;
        double u, v;
        Project(poses[ob.image], groups[group[ob.image]].data(), lens_of[ob.image], tie_points3[k], &u, &v);
        s2 += (u - ob.u) * (u - ob.u) + (v - ob.v) * (v - ob.v);
        ++m;
      }
    }
    report.tie_tracks = static_cast<int>(tracks.size());
    report.tie_observations = m;
    report.tie_rmse_px = m ? std::sqrt(s2 / m) : 0;
  }
  bool any_pinhole = false;
  for (size_t i = 0; i < n; ++i) any_pinhole |= adjust[i];
  if (any_pinhole) {  // else no pinhole solve ran
    report.converged = summary.IsSolutionUsable();
    report.solver_brief = summary.BriefReport() + "\n";
  }

  // Corrected cameras.
  for (size_t i = 0; i < n; ++i) {
    const auto* p = dynamic_cast<const PinholeCamera*>(cams[i]);
    if (p) {
      out[i] = std::make_unique<PinholeCamera>(adjust[i] ? ToCamera(*p, poses[i], groups[group[i]].data(), origin) : *p);
      images[i].adjusted = adjust[i];
      continue;
    }
    const auto* rpc = dynamic_cast<const RpcCamera*>(cams[i]);
    DIMKIT_CHECK(rpc != nullptr);
    if (rpc_ties) {
      out[i] = std::make_unique<RpcCamera>(rpc->Width(), rpc->Height(), rpc->coefficients(), rpc->world_crs(),
                                           rpc_ties->correction[i]);
      images[i].adjusted = rpc_ties->adjusted[i];
      images[i].note = rpc_ties->note[i];
      report.rpc_corrections.emplace_back(images[i].id, rpc_ties->correction[i]);
      continue;
    }
    // RPC: bias from the observations by linear least squares.
    std::vector<Eigen::Vector4d> rows;  // u0, v0, u_obs, v_obs
    for (const auto& ob : observations) {
      if (ob.image != images[i].id || by_id[ob.id]->role != GroundPoint::Role::kGcp) continue;
      const GroundPoint& g = *by_id[ob.id];
      RpcCamera plain(rpc->Width(), rpc->Height(), rpc->coefficients(), rpc->world_crs());
      Eigen::Vector3d uvh;
      if (plain.Project({g.x, g.y, g.z}, &uvh)) rows.emplace_back(uvh.x(), uvh.y(), ob.u, ob.v);
    }
    std::array<double, 6> c{0, 0, 0, 0, 0, 0};
    const size_t need = o.rpc_affine ? 3 : 1;
    if (rows.size() >= std::max<size_t>(need, 1) && static_cast<int>(rows.size()) >= (o.rpc_affine ? 3 : 1)) {
      if (o.rpc_affine) {
        Eigen::MatrixXd A(rows.size(), 3);
        Eigen::VectorXd bu(rows.size()), bv(rows.size());
        for (size_t k = 0; k < rows.size(); ++k) {
          const std::array<double, 3> row = RpcBiasRow(rows[k][0], rows[k][1]);
          A.row(k) << row[0], row[1], row[2];
          bu[k] = rows[k][2] - rows[k][0];
          bv[k] = rows[k][3] - rows[k][1];
        }
        const Eigen::Vector3d xu = A.colPivHouseholderQr().solve(bu), xv = A.colPivHouseholderQr().solve(bv);
        c = {xu[0], xu[1], xu[2], xv[0], xv[1], xv[2]};
      } else {
        for (const auto& r : rows) { c[0] += (r[2] - r[0]) / rows.size(); c[3] += (r[3] - r[1]) / rows.size(); }
      }
      images[i].adjusted = true;
    } else {
      images[i].note = "left unadjusted: not enough GCP observations for the RPC bias";
      c = rpc->correction();
    }
    out[i] = std::make_unique<RpcCamera>(rpc->Width(), rpc->Height(), rpc->coefficients(), rpc->world_crs(), c);
  }

  // Residuals before / after, per observation, image, and overall.
  double s2b = 0, s2a = 0;
  int m = 0;
  std::vector<double> img_b(n, 0), img_a(n, 0);
  std::vector<int> img_n(n, 0);
  for (size_t k = 0; k < observations.size(); ++k) {
    const GcpObservation& ob = observations[k];
    const GroundPoint& g = *by_id[ob.id];
    const size_t i = static_cast<size_t>(scene.FindImage(ob.image));
    ObservationResidual r;
    r.gcp = ob.id;
    r.image = ob.image;
    r.check = g.role == GroundPoint::Role::kCheck;
    r.su = ob.su;
    Eigen::Vector3d before, after;
    if (cams[i]->Project({g.x, g.y, g.z}, &before)) { r.du_before = before.x() - ob.u; r.dv_before = before.y() - ob.v; }
    if (out[i]->Project({g.x, g.y, g.z}, &after)) { r.du_after = after.x() - ob.u; r.dv_after = after.y() - ob.v; }
    r.used = images[i].adjusted && !r.check && !flagged[k];
    r.flagged = images[i].adjusted && !r.check && r.After() > o.flag_sigma * std::sqrt(2.0) * ob.su;
    if (!r.check) {
      s2b += r.Before() * r.Before();
      s2a += r.After() * r.After();
      ++m;
      img_b[i] += r.Before() * r.Before();
      img_a[i] += r.After() * r.After();
      ++img_n[i];
    }
    report.observations.push_back(r);
  }
  report.rmse_before = m ? std::sqrt(s2b / m) : 0;
  report.rmse_after = m ? std::sqrt(s2a / m) : 0;
  for (size_t i = 0; i < n; ++i) {
    images[i].rmse_before = img_n[i] ? std::sqrt(img_b[i] / img_n[i]) : 0;
    images[i].rmse_after = img_n[i] ? std::sqrt(img_a[i] / img_n[i]) : 0;
  }
  report.images = images;
  // Check points: triangulated from the corrected (pinhole) cameras.
  for (const auto& g : ground) {
    if (g.role != GroundPoint::Role::kCheck) continue;
    PixelObservations obs;
    for (const auto& ob : observations) {
      if (ob.id != g.id) continue;
      const auto* p = dynamic_cast<const PinholeCamera*>(out[scene.FindImage(ob.image)].get());
      if (p) obs.emplace_back(p, Eigen::Vector2d(ob.u, ob.v));
    }
    Eigen::Vector3d X;
    if (!Triangulate(obs, origin, &X)) continue;
    Eigen::Vector3d H = X;
    if (!TriangulateAtHeight(obs, g.z, &H)) H = {g.x, g.y, g.z};
    report.check_points.push_back({g.id, static_cast<int>(obs.size()), X.x() - g.x, X.y() - g.y, X.z() - g.z,
                                   H.x() - g.x, H.y() - g.y});
  }
  if (rpc_ties) {
    report.tie_tracks += rpc_ties->tracks;
    report.tie_observations += rpc_ties->observations;
    report.tie_rejected += rpc_ties->rejected;
    report.tie_rmse_px = rpc_ties->rmse_px;
    report.converged = rpc_ties->converged && (report.solver_brief.empty() || report.converged);
    report.solver_brief += rpc_ties->solver_brief;
    report.rpc_pairs = rpc_ties->pairs;
  }
  if (rep) *rep = report;
  return out;
}

nlohmann::json CoregisterReport::ToJson() const {
  using nlohmann::json;
  json obs = json::array();
  for (const auto& r : observations)
    obs.push_back({{"gcp", r.gcp}, {"image", r.image}, {"check", r.check}, {"used", r.used},
                   {"flagged", r.flagged}, {"su", r.su},
                   {"before", {{"du", r.du_before}, {"dv", r.dv_before}, {"d", r.Before()}}},
                   {"after", {{"du", r.du_after}, {"dv", r.dv_after}, {"d", r.After()}}}});
  json imgs = json::array();
  for (const auto& i : images)
    imgs.push_back({{"id", i.id}, {"adjusted", i.adjusted}, {"note", i.note}, {"observations", i.observations},
                    {"rmse_before_px", i.rmse_before}, {"rmse_after_px", i.rmse_after}});
  json checks = json::array();
  for (const auto& c : check_points)
    checks.push_back({{"id", c.id}, {"views", c.views}, {"dx", c.dx}, {"dy", c.dy}, {"dz", c.dz},
                      {"d", std::sqrt(c.dx * c.dx + c.dy * c.dy + c.dz * c.dz)},
                      {"dx_at_height", c.dx_at_height}, {"dy_at_height", c.dy_at_height}});
  const CheckSummary cs = SummariseChecks();
  int flagged = 0;
  for (const auto& r : observations) flagged += r.flagged;
  json rpc_pairs_json = json::array();
  for (const auto& p : rpc_pairs)
    rpc_pairs_json.push_back({{"a", p.a}, {"b", p.b}, {"tie_points", p.tie_points},
                              {"residual_rms_px", {{"before", p.rms_before}, {"after", p.rms_after}}},
                              {"vertical_parallax_rms_px", {{"before", p.parallax_before}, {"after", p.parallax_after}}}});
  json corrections_json = json::object();
  for (const auto& [id, c] : rpc_corrections) corrections_json[id] = c;
  return {{"dimkit", "coregister"}, {"rmse_before_px", rmse_before}, {"rmse_after_px", rmse_after},
          {"flagged", flagged}, {"converged", converged}, {"solver", solver_brief},
          {"tie_points", {{"tracks", tie_tracks}, {"observations", tie_observations},
                          {"rejected", tie_rejected}, {"rmse_px", tie_rmse_px}}},
          {"rpc_pairs", rpc_pairs_json}, {"rpc_corrections", corrections_json},
          {"images", imgs}, {"check_points", checks},
          {"check_summary", {{"count", cs.count}, {"planimetric_rms_m", cs.planimetric_rms},
                             {"height_rms_m", cs.height_rms},
                             {"planimetric_at_height_rms_m", cs.planimetric_at_height_rms}}},
          {"observations", obs}};
}

CoregisterReport::CheckSummary CoregisterReport::SummariseChecks() const {
  CheckSummary s;
  s.count = static_cast<int>(check_points.size());
  if (check_points.empty()) return s;
  for (const auto& c : check_points) {
    s.planimetric_rms += c.dx * c.dx + c.dy * c.dy;
    s.height_rms += c.dz * c.dz;
    s.planimetric_at_height_rms += c.dx_at_height * c.dx_at_height + c.dy_at_height * c.dy_at_height;
  }
  s.planimetric_rms = std::sqrt(s.planimetric_rms / s.count);
  s.height_rms = std::sqrt(s.height_rms / s.count);
  s.planimetric_at_height_rms = std::sqrt(s.planimetric_at_height_rms / s.count);
  return s;
}

std::string CoregisterReport::Markdown() const {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  s << "# Co-registration report\n\nRMSE over GCP observations: " << rmse_before << " px before, "
    << rmse_after << " px after.\n\n";
  if (tie_tracks > 0)
    s << "Tie points: " << tie_tracks << " tracks, " << tie_observations << " observations kept ("
      << tie_rejected << " rejected), RMSE " << tie_rmse_px << " px.\n\n";
  if (!rpc_pairs.empty()) {
    s << "RPC pairs on tie points (two-view residual and vertical parallax, RMS px):\n\n"
         "| pair | tie points | residual before | residual after | parallax before | parallax after |\n"
         "|---|---:|---:|---:|---:|---:|\n";
    for (const auto& p : rpc_pairs)
      s << "| " << p.a << "-" << p.b << " | " << p.tie_points << " | " << p.rms_before << " | " << p.rms_after << " | "
        << p.parallax_before << " | " << p.parallax_after << " |\n";
    s << "\n";
  }
  if (!rpc_corrections.empty()) {
    s << "RPC corrections (c0..c5: u' = u + c0 + c1 u + c2 v, v' = v + c3 + c4 u + c5 v):\n\n";
    for (const auto& [id, c] : rpc_corrections)
      s << "- " << id << ": " << c[0] << ", " << c[1] << ", " << c[2] << ", " << c[3] << ", " << c[4] << ", " << c[5] << "\n";
    s << "\n";
  }
  s << "| image | adjusted | GCP obs | RMSE before px | RMSE after px | note |\n|---|---|---:|---:|---:|---|\n";
  for (const auto& i : images)
    s << "| " << i.id << " | " << (i.adjusted ? "yes" : "no") << " | " << i.observations << " | "
      << i.rmse_before << " | " << i.rmse_after << " | " << i.note << " |\n";
  s << "\n## Check points (triangulated from the corrected cameras)\n\n"
       "Free: multi-view triangulation. At height: x, y with the height held at the ground point's.\n\n"
       "| id | views | dx m | dy m | dz m | dx at height m | dy at height m |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& c : check_points)
    s << "| " << c.id << " | " << c.views << " | " << c.dx << " | " << c.dy << " | " << c.dz << " | "
      << c.dx_at_height << " | " << c.dy_at_height << " |\n";
  if (!check_points.empty()) {
    const CheckSummary cs = SummariseChecks();
    s << "\nRMS: planimetric " << cs.planimetric_rms << " m, height " << cs.height_rms
      << " m (free); planimetric at the known height " << cs.planimetric_at_height_rms << " m.\n";
  }
  s << "\n## Flagged observations (|d| > the flag threshold after adjustment)\n\n";
  int flagged = 0;
  for (const auto& r : observations)
    if (r.flagged) {
      s << "- " << r.gcp << " in " << r.image << ": " << r.After() << " px (du " << r.du_after << ", dv " << r.dv_after << ")\n";
      ++flagged;
    }
  if (!flagged) s << "none\n";
  s << "\n## Solver\n\n" << solver_brief << "\n";
  return s.str();
}

}  // namespace dimkit::gt
