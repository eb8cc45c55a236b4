#include "gt/rpc_tie_points.h"

#include <cmath>
#include <memory>
#include <sstream>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include "core/error.h"
#include "core/view_geometry.h"

namespace dimkit::gt {
namespace {

using Correction = std::array<double, 6>;

void Apply(const Correction& c, double u0, double v0, double* u, double* v) { ApplyRpcBias(c, u0, v0, u, v); }

// Residual of one observation: the plain RPC's projection of the point, moved by the image's
// bias, minus the observed pixel, over sigma. The bias enters linearly (exact derivatives);
// the RPC's derivative by forward differences (the polynomial is smooth at centimetres).
class RpcObservationCost : public ceres::SizedCostFunction<2, 6, 3> {
 public:
  RpcObservationCost(const RpcCamera* plain, const Eigen::Vector3d& origin, double u, double v, double sigma)
      : plain_(plain), origin_(origin), u_(u), v_(v), inv_(1 / sigma) {}

  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const double* c = p[0];
    const Eigen::Vector3d X = origin_ + Eigen::Vector3d(p[1][0], p[1][1], p[1][2]);
    Eigen::Vector3d uvh;
    if (!plain_->Project(X, &uvh)) return false;
    const double u0 = uvh.x(), v0 = uvh.y();
    double u = 0, v = 0;
    ApplyRpcBias(c, u0, v0, &u, &v);
    r[0] = (u - u_) * inv_;
    r[1] = (v - v_) * inv_;
    if (!jac) return true;
    if (jac[0]) {
      const std::array<double, 3> row = RpcBiasRow(u0, v0);
      for (int k = 0; k < 3; ++k) {
        jac[0][k] = row[k] * inv_, jac[0][3 + k] = 0;
        jac[0][6 + k] = 0, jac[0][9 + k] = row[k] * inv_;
      }
    }
    if (jac[1]) {
      constexpr double kStep = 0.05;  // metres
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d Xk = X;
        Xk[k] += kStep;
        Eigen::Vector3d q;
        if (!plain_->Project(Xk, &q)) return false;
        const double du0 = (q.x() - u0) / kStep, dv0 = (q.y() - v0) / kStep;
        jac[1][k] = ((1 + c[1]) * du0 + c[2] * dv0) * inv_;
        jac[1][3 + k] = (c[4] * du0 + (1 + c[5]) * dv0) * inv_;
      }
    }
    return true;
  }

 private:
  const RpcCamera* plain_;
  Eigen::Vector3d origin_;
  double u_, v_, inv_;
};

// (c - c0) / sigma on the linear terms c1, c2, c4, c5.
struct AffinePrior {
  AffinePrior(const Correction& c0, double sigma_u, double sigma_v) : c0_(c0), su_(sigma_u), sv_(sigma_v) {}
  template <typename T>
  bool operator()(const T* c, T* r) const {
    r[0] = (c[1] - T(c0_[1])) / T(su_);
    r[1] = (c[2] - T(c0_[2])) / T(sv_);
    r[2] = (c[4] - T(c0_[4])) / T(su_);
    r[3] = (c[5] - T(c0_[5])) / T(sv_);
    return true;
  }
  Correction c0_;
  double su_, sv_;
};

// (c0 - c0_start, c3 - c3_start) / sigma.
struct ShiftPrior {
  ShiftPrior(const Correction& c0, double sigma) : c0_(c0), sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* c, T* r) const {
    r[0] = (c[0] - T(c0_[0])) / T(sigma_);
    r[1] = (c[3] - T(c0_[3])) / T(sigma_);
    return true;
  }
  Correction c0_;
  double sigma_;
};

// (z - z_dem) / sigma on a tie point's local position.
struct HeightPrior {
  HeightPrior(double z_local, double sigma) : z_(z_local), sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* dx, T* r) const {
    r[0] = (dx[2] - T(z_)) / T(sigma_);
    return true;
  }
  double z_, sigma_;
};

// Least-squares intersection of the lines of sight of `obs` (pixel, camera) pairs.
bool Intersect(const std::vector<std::pair<const Camera*, Eigen::Vector2d>>& obs, double height, Eigen::Vector3d* X) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& [cam, uv] : obs) {
    Eigen::Vector3d o, d;
    if (!LineOfSight(*cam, uv.x(), uv.y(), height, &o, &d)) continue;
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * o;
    ++n;
  }
  if (n < 2) return false;
  const Eigen::Vector3d x = A.ldlt().solve(b);
  if (!x.allFinite()) return false;
  *X = x;
  return true;
}

// The two-view figures of one tie point between a and b: squared reprojection residuals (summed
// over both views) and the squared distance of pb from a's epipolar line.
bool PairFigures(const Camera& a, const Camera& b, const Eigen::Vector2d& pa, const Eigen::Vector2d& pb,
                 double height0, double* res2, double* par2) {
  Eigen::Vector3d X;
  if (!Intersect({{&a, pa}, {&b, pb}}, height0, &X)) return false;
  Eigen::Vector3d qa, qb;
  if (!a.Project(X, &qa) || !b.Project(X, &qb)) return false;
  *res2 = (qa.head<2>() - pa).squaredNorm() + (qb.head<2>() - pb).squaredNorm();
  // a's line of sight through pa, 30 m either side of the point, seen in b.
  const double h = qa.z();
  Eigen::Vector3d e0, e1;
  if (!b.Project(a.Unproject(pa.x(), pa.y(), h - 30), &e0) || !b.Project(a.Unproject(pa.x(), pa.y(), h + 30), &e1))
    return false;
  const Eigen::Vector2d dir = (e1 - e0).head<2>();
  if (dir.norm() < 1e-9) return false;
  const Eigen::Vector2d w = pb - e0.head<2>();
  const double cross = dir.x() * w.y() - dir.y() * w.x();
  *par2 = cross * cross / dir.squaredNorm();
  return true;
}

}  // namespace

bool RpcImagesOverlap(const RpcCamera& a, const RpcCamera& b) {
  const RpcCoefficients& c = a.coefficients();
  for (double dh : {-0.5, 0.0, 0.5}) {
    const double h = c.height_off + dh * std::abs(c.height_scale);
    for (int iy = 0; iy <= 6; ++iy)
      for (int ix = 0; ix <= 6; ++ix) {
        const Eigen::Vector3d X = a.Unproject((a.Width() - 1) * ix / 6.0, (a.Height() - 1) * iy / 6.0, h);
        Eigen::Vector3d q;
        if (X.allFinite() && b.Project(X, &q) && q.x() >= -0.5 && q.y() >= -0.5 && q.x() < b.Width() - 0.5 &&
            q.y() < b.Height() - 0.5)
          return true;
      }
  }
  return false;
}

RpcTieResult AdjustRpcOnTiePoints(const std::vector<const RpcCamera*>& cams, const std::vector<std::string>& ids,
                                  const std::vector<Track>& tracks, const std::vector<RpcGcpObservation>& gcps,
                                  const RpcTieOptions& o) {
  const size_t n = cams.size();
  DIMKIT_CHECK(ids.size() == n);
  RpcTieResult res;
  res.correction.assign(n, Correction{0, 0, 0, 0, 0, 0});
  res.adjusted.assign(n, false);
  res.note.assign(n, "");
  std::vector<std::unique_ptr<RpcCamera>> plain(n);
  int rpc_count = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!cams[i]) continue;
    ++rpc_count;
    res.correction[i] = cams[i]->correction();
    plain[i] = std::make_unique<RpcCamera>(cams[i]->Width(), cams[i]->Height(), cams[i]->coefficients(),
                                           cams[i]->world_crs());
  }
  // Every RPC image must overlap another: an image nothing can tie is a wrong scene.
  for (size_t i = 0; i < n && rpc_count > 1; ++i) {
    if (!cams[i]) continue;
    bool any = false;
    for (size_t j = 0; j < n && !any; ++j)
      if (j != i && cams[j]) any = RpcImagesOverlap(*cams[i], *cams[j]) || RpcImagesOverlap(*cams[j], *cams[i]);
    DIMKIT_REQUIRE(any, "coregister --tie-points: image '", ids[i],
                   "' overlaps no other image of the scene (its RPC footprint), so no tie point can orient it");
  }
  DIMKIT_REQUIRE(rpc_count >= 2 || !gcps.empty(), "coregister --tie-points: ", rpc_count,
                 " RPC image(s) and no GCP: a relative orientation needs two images");

  // Tracks restricted to the RPC images, triangulated from the given cameras.
  struct Obs { size_t image; double u, v; };
  std::vector<std::vector<Obs>> obs;
  std::vector<Eigen::Vector3d> points;
  std::vector<int> count(n, 0);
  for (const Track& t : tracks) {
    std::vector<Obs> kept;
    std::vector<std::pair<const Camera*, Eigen::Vector2d>> rays;
    for (const TieObservation& ob : t)
      if (ob.image < n && cams[ob.image]) {
        kept.push_back({ob.image, ob.u, ob.v});
        rays.emplace_back(cams[ob.image], Eigen::Vector2d(ob.u, ob.v));
      }
    if (kept.size() < 2) continue;
    Eigen::Vector3d X;
    if (!Intersect(rays, cams[kept[0].image]->coefficients().height_off, &X)) continue;
    obs.push_back(kept);
    points.push_back(X);
    for (const Obs& k : kept) ++count[k.image];
  }
  res.tracks = int(points.size());
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const auto& X : points) origin += X / double(points.size());
  if (points.empty() && !gcps.empty()) origin = gcps[0].ground;

  // Which images move, and the gauge.
  int fixed = o.fixed;
  if (fixed < 0 && gcps.empty())
    for (size_t i = 0; i < n && fixed < 0; ++i)
      if (cams[i]) fixed = int(i);
  std::vector<int> gcp_count(n, 0);
  for (const auto& g : gcps) ++gcp_count[g.image];
  std::vector<bool> moves(n, false);
  for (size_t i = 0; i < n; ++i) {
    if (!cams[i]) continue;
    if (int(i) == fixed) {
      res.note[i] = gcps.empty() ? "held (the gauge of the relative orientation)" : "held (--fixed)";
      continue;
    }
    if (count[i] < o.min_observations && gcp_count[i] < (o.affine ? 3 : 1)) {
      res.note[i] = StrCat("left as it was: ", count[i], " tie observation(s), at least ", o.min_observations, " needed");
      continue;
    }
    moves[i] = true;
  }

  const std::vector<Eigen::Vector3d> points0 = points;  // as triangulated from the given cameras
  std::vector<std::vector<uint8_t>> keep(obs.size());
  for (size_t k = 0; k < obs.size(); ++k) keep[k].assign(obs[k].size(), 1);
  std::vector<Eigen::Vector3d> dx(points.size());
  std::vector<Eigen::Vector3d> gdx(gcps.size());
  std::ostringstream brief;
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t k = 0; k < points.size(); ++k) dx[k] = points[k] - origin;
    std::vector<Correction> c = res.correction;
    for (size_t i = 0; i < n; ++i)
      if (cams[i]) c[i] = cams[i]->correction();
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (size_t k = 0; k < obs.size(); ++k)
      for (size_t j = 0; j < obs[k].size(); ++j) {
        if (!keep[k][j]) continue;
        const Obs& ob = obs[k][j];
        problem.AddResidualBlock(new RpcObservationCost(plain[ob.image].get(), origin, ob.u, ob.v, o.sigma_px),
                                 new ceres::HuberLoss(o.huber_px / o.sigma_px), c[ob.image].data(), dx[k].data());
      }
    if (o.terrain) {
      int covered = 0;
      for (size_t k = 0; k < points.size(); ++k) {
        const std::optional<double> h = o.terrain->HeightAt(points[k].x(), points[k].y());
        if (!h) continue;
        ++covered;
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<HeightPrior, 1, 3>(
                                     new HeightPrior(*h - origin.z(), o.terrain_sigma_m)),
                                 new ceres::HuberLoss(2.0), dx[k].data());
      }
      DIMKIT_REQUIRE(covered > 0 || points.empty(), o.terrain->Path(), ": the DEM covers none of the ",
                     points.size(), " tie points");
      if (pass == 0) brief << "DEM height prior on " << covered << " of " << points.size() << " tie points ("
                           << o.terrain->Describe() << ", sigma " << o.terrain_sigma_m << " m)\n";
    }
    for (size_t g = 0; g < gcps.size(); ++g) {
      gdx[g] = gcps[g].ground - origin;
      const RpcGcpObservation& ob = gcps[g];
      problem.AddResidualBlock(new RpcObservationCost(plain[ob.image].get(), origin, ob.u, ob.v, ob.su), nullptr,
                               c[ob.image].data(), gdx[g].data());
      problem.SetParameterBlockConstant(gdx[g].data());
    }
    for (size_t i = 0; i < n; ++i) {
      if (!cams[i] || !problem.HasParameterBlock(c[i].data())) continue;
      if (!moves[i]) {
        problem.SetParameterBlockConstant(c[i].data());
        continue;
      }
      // The shift's component along the epipolar direction is, without GCPs, the same as a
      // height offset of every tie point: a weak prior (shift_prior_px) picks the smallest shift,
      // i.e. the component across the epipolar lines, the vertical parallax.
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ShiftPrior, 2, 6>(new ShiftPrior(c[i], o.shift_prior_px)),
                               nullptr, c[i].data());
      if (!o.affine) {
        problem.SetManifold(c[i].data(), new ceres::SubsetManifold(6, {1, 2, 4, 5}));
      } else {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AffinePrior, 4, 6>(new AffinePrior(
                                     c[i], o.affine_prior_px / cams[i]->Width(), o.affine_prior_px / cams[i]->Height())),
                                 nullptr, c[i].data());
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = o.max_iterations;
    so.num_threads = 1;  // the RPC transformer serialises projections anyway
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    brief << "pass " << pass + 1 << ": " << summary.BriefReport() << "\n";
    res.converged = summary.termination_type == ceres::CONVERGENCE;
    for (size_t i = 0; i < n; ++i)
      if (moves[i]) res.correction[i] = c[i];
    if (pass == 1) break;
    // Pass 1 -> 2: drop the tie observations beyond reject_px.
    for (size_t k = 0; k < obs.size(); ++k)
      for (size_t j = 0; j < obs[k].size(); ++j) {
        const Obs& ob = obs[k][j];
        Eigen::Vector3d q;
        if (!plain[ob.image]->Project(origin + dx[k], &q)) { keep[k][j] = 0; ++res.rejected; continue; }
        double u, v;
        Apply(c[ob.image], q.x(), q.y(), &u, &v);
        if (std::hypot(u - ob.u, v - ob.v) > o.reject_px) { keep[k][j] = 0; ++res.rejected; }
      }
    for (size_t k = 0; k < points.size(); ++k) points[k] = origin + dx[k];
  }
  res.solver_brief = brief.str();
  for (size_t i = 0; i < n; ++i) res.adjusted[i] = moves[i];

  // Figures after: RMS over the kept tie observations.
  double s2 = 0;
  int m = 0;
  for (size_t k = 0; k < obs.size(); ++k)
    for (size_t j = 0; j < obs[k].size(); ++j) {
      if (!keep[k][j]) continue;
      const Obs& ob = obs[k][j];
      Eigen::Vector3d q;
      if (!plain[ob.image]->Project(origin + dx[k], &q)) continue;
      double u, v;
      Apply(res.correction[ob.image], q.x(), q.y(), &u, &v);
      s2 += (u - ob.u) * (u - ob.u) + (v - ob.v) * (v - ob.v);
      ++m;
    }
  res.observations = m;
  res.rmse_px = m ? std::sqrt(s2 / m) : 0;

  // Per pair, before and after: two-view residual and vertical parallax.
  std::vector<std::unique_ptr<RpcCamera>> after(n);
  for (size_t i = 0; i < n; ++i)
    if (cams[i])
      after[i] = std::make_unique<RpcCamera>(cams[i]->Width(), cams[i]->Height(), cams[i]->coefficients(),
                                             cams[i]->world_crs(), res.correction[i]);
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 1; b < n; ++b) {
      if (!cams[a] || !cams[b]) continue;
      RpcPairReport pr;
      pr.a = ids[a];
      pr.b = ids[b];
      double rb = 0, pb2 = 0, ra = 0, pa2 = 0;
      int nb = 0, na = 0;
      for (size_t k = 0; k < obs.size(); ++k) {
        const Obs* oa = nullptr;
        const Obs* ob = nullptr;
        bool kept = true;
        for (size_t j = 0; j < obs[k].size(); ++j) {
          if (obs[k][j].image == a) { oa = &obs[k][j]; kept &= keep[k][j] != 0; }
          if (obs[k][j].image == b) { ob = &obs[k][j]; kept &= keep[k][j] != 0; }
        }
        // Both figures over the tie points the solve kept: the outliers it dropped would
        // otherwise dominate "before".
        if (!oa || !ob || !kept) continue;
        ++pr.tie_points;
        const Eigen::Vector2d pa(oa->u, oa->v), pbv(ob->u, ob->v);
        double r2, p2;
        if (PairFigures(*cams[a], *cams[b], pa, pbv, points0[k].z(), &r2, &p2)) { rb += r2; pb2 += p2; ++nb; }
        if (PairFigures(*after[a], *after[b], pa, pbv, (origin + dx[k]).z(), &r2, &p2)) { ra += r2; pa2 += p2; ++na; }
      }
      if (pr.tie_points == 0) continue;
      pr.rms_before = nb ? std::sqrt(rb / (2.0 * nb)) : 0;
      pr.parallax_before = nb ? std::sqrt(pb2 / nb) : 0;
      pr.rms_after = na ? std::sqrt(ra / (2.0 * na)) : 0;
      pr.parallax_after = na ? std::sqrt(pa2 / na) : 0;
      res.pairs.push_back(pr);
    }
  return res;
}

}  // namespace dimkit::gt
