// Every stage through every lens representation: the tiny synthetic scene (with distortion) is
// written three times, its cameras held as OpenCV's coefficients, as a MicMac chain (Fraser about
// the principal point, in MicMac pixels) and as Metashape's model (P1 and P2 swapped). The three
// are the same function, so gt, match, fuse, export-pairs and coregister must give the same
// results: a stage that reads OpenCV's coefficients directly (and so ignores another lens) shows
// up as a gap of pixels.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/camera.h"
#include "io/raster_io.h"
#include "io/scene_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_util.h"

namespace dimkit {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;

// OpenCV's k1 k2 p1 p2 k3 as MicMac's Fraser about PP (pixels) or Metashape's model.
Lens AsMicmac(const PinholeCamera& c) {
  const OpenCvDistortion d = c.distortion();
  const double f = c.fx(), f2 = f * f;
  Lens l;
  l.model = LensModel::kMicmac;
  MicmacTerm t;
  t.kind = MicmacTerm::Kind::kFraser;
  // MicMac pixels = dimkit pixels here, the ideal pixel PP + F (a, b): the centre is PP.
  t.cx = c.cx(), t.cy = c.cy();
  t.k = {d.k1 / f2, d.k2 / (f2 * f2), d.k3 / (f2 * f2 * f2)};
  t.p1 = d.p2 / f, t.p2 = d.p1 / f;
  l.terms.push_back(t);
  return l;
}

Lens AsMetashape(const PinholeCamera& c) {
  const OpenCvDistortion d = c.distortion();
  Lens l;
  l.model = LensModel::kMetashape;
  l.c = {d.k1, d.k2, d.k3, 0, d.p2, d.p1, 0, 0, 0, 0};
  return l;
}

// The scene again with each camera's lens re-expressed; images, Lidar and GCPs shared.
std::string Rewrite(const std::string& scene_path, const std::string& out_dir, Lens (*as)(const PinholeCamera&)) {
  Scene s = io::ReadScene(scene_path);
  fs::create_directories(out_dir + "/cameras");
  for (SceneImage& im : s.images) {
    const auto cam = io::ReadCamera(im.camera_path, s.crs);
    const auto& p = dynamic_cast<const PinholeCamera&>(*cam);
    EXPECT_FALSE(p.distortion().IsZero());
    const PinholeCamera q = PinholeCamera::WithLens(p.Width(), p.Height(), p.fx(), p.fy(), p.cx(), p.cy(), as(p),
                                                    p.rotation(), p.center());
    im.camera_path = out_dir + "/cameras/" + im.id + ".json";
    io::WritePinholeCamera(im.camera_path, q);
  }
  io::WriteScene(out_dir + "/scene.json", s);
  return out_dir + "/scene.json";
}

// Fraction of pixels of two rasters that agree within `tol` (both invalid counts as agreeing).
double Agreement(const std::string& a, const std::string& b, double tol) {
  const RasterF x = io::ReadFloatRaster(a), y = io::ReadFloatRaster(b);
  if (x.Width() != y.Width() || x.Height() != y.Height()) return 0;
  size_t same = 0;
  for (size_t i = 0; i < x.Vector().size(); ++i) {
    const float u = x.Vector()[i], v = y.Vector()[i];
    same += (!IsValid(u) && !IsValid(v)) || (IsValid(u) && IsValid(v) && std::abs(u - v) <= tol);
  }
  return double(same) / double(x.Vector().size());
}

TEST(LensPipeline, EveryStageGivesTheSameResultsThroughEveryLensModel) {
  testing::ScratchDir dir;
  std::ifstream tiny(std::string(DIMKIT_SOURCE_DIR) + "/data-samples/tiny.json");
  std::string config((std::istreambuf_iterator<char>(tiny)), std::istreambuf_iterator<char>());
  config.replace(config.find("\"cameras\": {"), 12,
                 "\"cameras\": { \"distortion\": { \"k1\": -0.12, \"k2\": 0.04, \"p1\": 0.0015, \"p2\": -0.001, "
                 "\"k3\": -0.01 },");
  std::ofstream(dir.Path("synth.json")) << config;
  ASSERT_EQ(RunCli({"synth", "--config", dir.Path("synth.json"), "--out", dir.Path("s"), "-q"}).code, 0);
  const std::string base = dir.Path("s/scene.json");
  const std::vector<std::pair<std::string, std::string>> scenes = {
      {"opencv", base},
      {"micmac", Rewrite(base, dir.Path("m"), AsMicmac)},
      {"metashape", Rewrite(base, dir.Path("t"), AsMetashape)}};
  for (const auto& [name, scene] : scenes) {
    const std::string o = dir.Path("out_" + name);
    ASSERT_EQ(RunCli({"gt", scene, "--out", o + "/gt", "--images", "v00,v01,v02", "-q"}).code, 0) << name;
    ASSERT_EQ(RunCli({"match", scene, "--ref", "v01", "--views", "v00,v02", "--out", o + "/match.tif", "-q"}).code, 0)
        << name;
    ASSERT_EQ(RunCli({"fuse", scene, "--ref", "v01", "--views", "v00,v02", "--out", o + "/fuse.tif", "-q"}).code, 0)
        << name;
    const auto pairs = RunCli({"export-pairs", scene, "--gt", o + "/gt", "--images", "v00,v01,v02", "--out",
                               o + "/pairs", "--tile", "128", "--tile-overlap", "32", "-q"});
    ASSERT_EQ(pairs.code, 0) << name << pairs.err;
    const auto co = RunCli({"coregister", scene, "--out", o + "/co/scene.json", "-q"});
    ASSERT_EQ(co.code, 0) << name << co.err;
  }
  // --refine-intrinsics adjusts OpenCV's coefficients: another model's are held, so it is refused
  // unless they are frozen, then f, cx, cy alone move.
  const auto refine = RunCli({"coregister", scenes[1].second, "--out", dir.Path("r/scene.json"), "--refine-intrinsics"});
  EXPECT_EQ(refine.code, 2);
  EXPECT_NE(refine.err.find("has a micmac lens"), std::string::npos) << refine.err;
  const auto frozen = RunCli({"coregister", scenes[1].second, "--out", dir.Path("r/scene.json"), "--refine-intrinsics",
                              "--freeze", "k1,k2,k3,p1,p2", "-q"});
  EXPECT_EQ(frozen.code, 0) << frozen.err;
  const std::string ref = dir.Path("out_opencv");
  for (const std::string name : {"micmac", "metashape"}) {
    const std::string o = dir.Path("out_" + name);
    EXPECT_GT(Agreement(ref + "/gt/v01/depth.tif", o + "/gt/v01/depth.tif", 1e-3), 0.999) << name;
    EXPECT_GT(Agreement(ref + "/match.tif", o + "/match.tif", 1e-3), 0.995) << name;
    EXPECT_GT(Agreement(ref + "/fuse.tif", o + "/fuse.tif", 1e-3), 0.995) << name;
    // Rectification: OpenCV's maps against dimkit's own through the lens (float maps, OpenCV's
    // iterative undistortion): the same to a few thousandths of a pixel.
    int tiles = 0;
    for (const auto& e : fs::recursive_directory_iterator(ref + "/pairs")) {
      if (e.path().extension() != ".tif") continue;
      const std::string other = o + "/pairs/" + fs::relative(e.path(), ref + "/pairs").string();
      ASSERT_TRUE(fs::exists(other)) << other;
      EXPECT_GT(Agreement(e.path().string(), other, 0.05), 0.99) << other;
      ++tiles;
    }
    EXPECT_GT(tiles, 0);
    const Scene a = io::ReadScene(ref + "/co/scene.json"), b = io::ReadScene(o + "/co/scene.json");
    for (size_t i = 0; i < a.images.size(); ++i) {
      const auto ca = io::ReadCamera(a.images[i].camera_path, a.crs), cb = io::ReadCamera(b.images[i].camera_path, b.crs);
      const auto& pa = dynamic_cast<const PinholeCamera&>(*ca);
      const auto& pb = dynamic_cast<const PinholeCamera&>(*cb);
      EXPECT_LT((pa.center() - pb.center()).norm(), 1e-4) << name << " " << a.images[i].id;
      EXPECT_EQ(pb.lens().model, name == "micmac" ? LensModel::kMicmac : LensModel::kMetashape);
    }
  }
}

}  // namespace
}  // namespace dimkit
