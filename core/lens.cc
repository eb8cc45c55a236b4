#include "core/lens.h"

#include <cmath>

namespace dimkit {
namespace {
struct ModelName {
  LensModel model;
  const char* name;
};
constexpr ModelName kNames[] = {
    {LensModel::kNone, "none"},           {LensModel::kOpenCv, "opencv"},
    {LensModel::kOpenCvFisheye, "opencv_fisheye"}, {LensModel::kFov, "fov"},
    {LensModel::kThinPrismFisheye, "thin_prism_fisheye"}, {LensModel::kMetashape, "metashape"},
    {LensModel::kMicmac, "micmac"}};
}  // namespace

std::string LensModelName(LensModel model) {
  for (const auto& n : kNames)
    if (n.model == model) return n.name;
  return "?";
}

std::optional<LensModel> LensModelFromName(const std::string& name) {
  for (const auto& n : kNames)
    if (name == n.name) return n.model;
  return std::nullopt;
}

const std::vector<std::string>& LensCoefficientNames(LensModel model) {
  static const std::vector<std::string> none, opencv{"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"},
      fisheye{"k1", "k2", "k3", "k4"}, fov{"omega"}, prism{"k1", "k2", "p1", "p2", "k3", "k4", "sx1", "sy1"},
      metashape{"k1", "k2", "k3", "k4", "p1", "p2", "p3", "p4", "b1", "b2"};
  switch (model) {
    case LensModel::kOpenCv: return opencv;
    case LensModel::kOpenCvFisheye: return fisheye;
    case LensModel::kFov: return fov;
    case LensModel::kThinPrismFisheye: return prism;
    case LensModel::kMetashape: return metashape;
    default: return none;
  }
}

std::string MicmacTermName(MicmacTerm::Kind kind) {
  switch (kind) {
    case MicmacTerm::Kind::kRadial: return "radial";
    case MicmacTerm::Kind::kFraser: return "fraser";
    case MicmacTerm::Kind::kEbner: return "ebner";
    case MicmacTerm::Kind::kDcBrown: return "dcbrown";
  }
  return "?";
}

bool Lens::IsNone() const {
  if (model == LensModel::kNone) return true;
  if (model == LensModel::kMicmac) return terms.empty() && !has_affine;
  if (model == LensModel::kFov) return false;  // omega = 0 is the identity only in the limit
  for (double v : c)
    if (v != 0) return false;
  return true;
}

bool Lens::IsOpenCv() const {
  return model == LensModel::kNone || IsNone() || (model == LensModel::kOpenCv && c[5] == 0 && c[6] == 0 && c[7] == 0);
}

bool Lens::AllFinite() const {
  for (double v : c)
    if (!std::isfinite(v)) return false;
  for (const MicmacTerm& t : terms) {
    for (double v : t.k)
      if (!std::isfinite(v)) return false;
    for (double v : {t.cx, t.cy, t.p1, t.p2, t.b1, t.b2, t.state})
      if (!std::isfinite(v)) return false;
    if (std::isnan(t.rmax)) return false;
  }
  for (double v : affine)
    if (!std::isfinite(v)) return false;
  return std::isfinite(frame_scale) && frame_scale > 0 && std::isfinite(frame_x) && std::isfinite(frame_y);
}

Lens Lens::Cropped(double x0, double y0) const {
  Lens l = *this;
  // native = s (u + x0) + o for the window's pixel u.
  l.frame_x += frame_scale * x0;
  l.frame_y += frame_scale * y0;
  return l;
}

Lens Lens::Scaled(double s) const {
  Lens l = *this;
  // A level pixel u_s is full-resolution pixel s (u_s + 0.5) - 0.5.
  l.frame_x += frame_scale * (0.5 * s - 0.5);
  l.frame_y += frame_scale * (0.5 * s - 0.5);
  l.frame_scale *= s;
  return l;
}

}  // namespace dimkit
