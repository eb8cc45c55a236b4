#include "io/scene_io.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace dimkit::io {
namespace {

const char* kCamera = R"({ "model": "pinhole", "width": 1000, "height": 800,
  "fx": 2000.0, "fy": 2000.0, "cx": 499.5, "cy": 399.5,
  "distortion": { "k1": 0.01, "k2": 0, "p1": 0, "p2": 0, "k3": 0 },
  "rotation": [[1,0,0],[0,-1,0],[0,0,-1]],
  "center": [1000.0, 2000.0, 500.0] })";

void Write(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(CameraJson, ReadsFormatsMdExampleAndRoundTrips) {
  testing::ScratchDir dir;
  Write(dir.Path("a.json"), kCamera);
  const auto cam = ReadCamera(dir.Path("a.json"));
  const auto* p = dynamic_cast<const PinholeCamera*>(cam.get());
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->Width(), 1000);
  EXPECT_DOUBLE_EQ(p->distortion().k1, 0.01);
  EXPECT_DOUBLE_EQ(p->center().y(), 2000);
  WritePinholeCamera(dir.Path("b.json"), *p);
  const auto again = ReadCamera(dir.Path("b.json"));
  Eigen::Vector3d a, b;
  ASSERT_TRUE(cam->Project({1010, 1990, 3}, &a));
  ASSERT_TRUE(again->Project({1010, 1990, 3}, &b));
  EXPECT_EQ(a, b);
}

TEST(CameraJson, DistortionMayBeOmitted) {
  testing::ScratchDir dir;
  std::string text = kCamera;
  text = Replace(text, R"("distortion": { "k1": 0.01, "k2": 0, "p1": 0, "p2": 0, "k3": 0 },)", "");
  Write(dir.Path("a.json"), text);
  const auto cam = ReadCamera(dir.Path("a.json"));
  EXPECT_TRUE(dynamic_cast<const PinholeCamera*>(cam.get())->distortion().IsZero());
}

TEST(CameraJson, ErrorsNameFileFieldAndExpectation) {
  testing::ScratchDir dir;
  const std::string p = dir.Path("c.json");
  auto check = [&](const std::string& text, std::initializer_list<std::string> needles) {
    Write(p, text);
    try {
      ReadCamera(p);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      for (const auto& n : needles)
        EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what() << " / " << n;
    }
  };
  check(Replace(kCamera, R"("fx": 2000.0, )", ""), {"c.json", "'fx'", "missing"});
  check(Replace(kCamera, R"("fx": 2000.0)", R"("fx": "2000")"), {"'fx'", "expected a number", "a string"});
  check(Replace(kCamera, R"("fx": 2000.0)", R"("fx": -5)"), {"'fx'", "positive"});
  check(Replace(kCamera, R"("pinhole")", R"("fisheye")"), {"'model'", "pinhole", "rpc", "fisheye"});
  check(Replace(kCamera, R"("cx": 499.5)", R"("cx": 499.5, "skew": 0)"), {"unknown field 'skew'"});
  check(Replace(kCamera, R"("k1": 0.01)", R"("k4": 0.01)"), {"'distortion.k4'"});
  check(Replace(kCamera, "[0,-1,0]", "[0,-2,0]"), {"'rotation'", "orthonormal"});
  check(Replace(kCamera, "[0,0,-1]]", "[0,0,1]]"), {"'rotation'", "reflection"});
  check(Replace(kCamera, "[1000.0, 2000.0, 500.0]", "[1000.0, 2000.0]"), {"'center'", "3 numbers"});
  check(Replace(kCamera, R"("width": 1000)", R"("width": 10.5)"), {"'width'", "positive integer"});
  check("{ \"model\": \"pinhole\", ", {"c.json:1:", "invalid JSON"});
}

TEST(SceneJson, ResolvesRelativePathsAgainstTheManifest) {
  testing::ScratchDir dir;
  Write(dir.Path("proj/scene.json"), R"({ "name": "toulouse-block", "crs": "EPSG:2154", "gsd": 0.08,
    "images": [ { "id": "a", "image": "images/a.tif", "camera": "cameras/a.json" },
                { "id": "b", "image": "/abs/b.tif", "camera": "../elsewhere/b.json" } ],
    "lidar": [ "lidar/tile_0.las" ],
    "gcp": { "ground": "gcp/ground.csv", "observations": "gcp/observations.csv" } })");
  const Scene s = ReadScene(dir.Path("proj/scene.json"));
  EXPECT_EQ(s.name, "toulouse-block");
  EXPECT_EQ(s.crs, "EPSG:2154");
  EXPECT_DOUBLE_EQ(*s.gsd, 0.08);
  ASSERT_EQ(s.images.size(), 2u);
  EXPECT_EQ(s.images[0].image_path, dir.Path("proj/images/a.tif"));
  EXPECT_EQ(s.images[1].image_path, "/abs/b.tif");
  EXPECT_EQ(s.images[1].camera_path, dir.Path("elsewhere/b.json"));
  EXPECT_EQ(s.lidar[0], dir.Path("proj/lidar/tile_0.las"));
  EXPECT_EQ(s.gcp_observations, dir.Path("proj/gcp/observations.csv"));
  EXPECT_EQ(s.FindImage("b"), 1);
  // Written back relative, read back equal.
  WriteScene(dir.Path("proj/copy.json"), s);
  const Scene t = ReadScene(dir.Path("proj/copy.json"));
  EXPECT_EQ(t.images[0].camera_path, s.images[0].camera_path);
  EXPECT_EQ(t.lidar, s.lidar);
}

TEST(SceneJson, Errors) {
  testing::ScratchDir dir;
  const std::string p = dir.Path("s.json");
  Write(p, R"({ "images": [] })");
  EXPECT_INPUT_ERROR(ReadScene(p), "s.json", "'images'", "non-empty");
  Write(p, R"({ "images": [ { "id": "a", "image": "a.tif" } ] })");
  EXPECT_INPUT_ERROR(ReadScene(p), "'images[0].camera'", "missing");
  Write(p, R"({ "images": [ { "id": "a", "image": "a.tif", "camera": "a.json" },
                            { "id": "a", "image": "b.tif", "camera": "b.json" } ] })");
  EXPECT_INPUT_ERROR(ReadScene(p), "'images[1].id'", "twice");
  Write(p, R"({ "gsd": 0, "images": [ { "id": "a", "image": "a.tif", "camera": "a.json" } ] })");
  EXPECT_INPUT_ERROR(ReadScene(p), "'gsd'", "positive");
  Write(p, R"({ "lidars": [], "images": [ { "id": "a", "image": "a.tif", "camera": "a.json" } ] })");
  EXPECT_INPUT_ERROR(ReadScene(p), "unknown field 'lidars'");
  Write(p, R"({ "lidar": [3], "images": [ { "id": "a", "image": "a.tif", "camera": "a.json" } ] })");
  EXPECT_INPUT_ERROR(ReadScene(p), "'lidar[0]'", "a string");
}

TEST(RpcCameraJson, NeedsSceneCrsAndReadsCorrection) {
  testing::ScratchDir dir;
  RpcCoefficients c;
  c.line_off = 100; c.samp_off = 100; c.lat_off = 43.6; c.long_off = 1.44; c.height_off = 0;
  c.line_scale = 100; c.samp_scale = 100; c.lat_scale = 0.01; c.long_scale = 0.01;
  c.height_scale = 100;
  c.line_num[2] = -1; c.samp_num[1] = 1; c.line_den[0] = 1; c.samp_den[0] = 1;
  WriteRpcTxt(dir.Path("rpc/img_RPC.TXT"), c);
  WriteRpcCamera(dir.Path("img.json"), 200, 200, dir.Path("rpc/img_RPC.TXT"),
                 {0.5, 0, 0, -0.5, 0, 0});
  EXPECT_INPUT_ERROR(ReadCamera(dir.Path("img.json"), ""), "img.json", "crs");
  const auto cam = ReadCamera(dir.Path("img.json"), "EPSG:4979");
  ASSERT_EQ(cam->Model(), "rpc");
  EXPECT_TRUE(cam->ValueIsHeight());
  Eigen::Vector3d uvh;
  ASSERT_TRUE(cam->Project({1.44, 43.6, 0}, &uvh));
  EXPECT_NEAR(uvh.x(), 100 + 0.5, 1e-9);  // samp_off (GDAL adds 0.5, we take it off) + correction
  EXPECT_NEAR(uvh.y(), 100 - 0.5, 1e-9);
  std::ofstream(dir.Path("rpc/bad_RPC.TXT")) << "LINE_OFF: 1\n";
  WriteRpcCamera(dir.Path("bad.json"), 200, 200, dir.Path("rpc/bad_RPC.TXT"), {});
  EXPECT_INPUT_ERROR(ReadCamera(dir.Path("bad.json"), "EPSG:4979"), "bad.json", "SAMP_OFF",
                     "missing");
}

TEST(GcpCsv, ReadsRequiredAndOptionalColumnsInAnyOrder) {
  testing::ScratchDir dir;
  Write(dir.Path("g.csv"), "z,id,x,y,role,sx\n10.5,g1,600000.25,6800000.5,gcp,0.05\n"
                           "11,g2,600001,6800001,check,\n\n");
  const auto g = ReadGroundPoints(dir.Path("g.csv"));
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0].id, "g1");
  EXPECT_DOUBLE_EQ(g[0].x, 600000.25);
  EXPECT_DOUBLE_EQ(*g[0].sx, 0.05);
  EXPECT_FALSE(g[0].sz.has_value());
  EXPECT_EQ(g[1].role, GroundPoint::Role::kCheck);
  EXPECT_FALSE(g[1].sx.has_value());
  Write(dir.Path("o.csv"), "id,image,u,v\ng1,a,10.5,20.25\n");
  const auto o = ReadObservations(dir.Path("o.csv"));
  ASSERT_EQ(o.size(), 1u);
  EXPECT_DOUBLE_EQ(o[0].su, 0.5);  // formats.md default
  // Round trip through the writers.
  WriteGroundPoints(dir.Path("g2.csv"), g);
  EXPECT_EQ(ReadGroundPoints(dir.Path("g2.csv"))[1].role, GroundPoint::Role::kCheck);
  WriteObservations(dir.Path("o2.csv"), o);
  EXPECT_DOUBLE_EQ(ReadObservations(dir.Path("o2.csv"))[0].v, 20.25);
}

TEST(GcpCsv, Errors) {
  testing::ScratchDir dir;
  const std::string p = dir.Path("g.csv");
  Write(p, "id,x,y\ng1,1,2\n");
  EXPECT_INPUT_ERROR(ReadGroundPoints(p), "g.csv", "required column 'z'");
  Write(p, "id,x,y,z\ng1,1,two,3\n");
  EXPECT_INPUT_ERROR(ReadGroundPoints(p), "g.csv", "line 2", "column 'y'", "'two'");
  Write(p, "id,x,y,z,name\ng1,1,2,3,corner\n");
  EXPECT_INPUT_ERROR(ReadGroundPoints(p), "unknown column 'name'");
  Write(p, "id,x,y,z\ng1,1,2\n");
  EXPECT_INPUT_ERROR(ReadGroundPoints(p), "line 2", "expected 4");
  Write(p, "id,x,y,z,role\ng1,1,2,3,tie\n");
  EXPECT_INPUT_ERROR(ReadGroundPoints(p), "'role'", "'tie'");
  Write(p, "id,x,y,z\ng1,1,2,3\ng1,4,5,6\n");
  EXPECT_INPUT_ERROR(ReadGroundPoints(p), "line 3", "twice");
  Write(p, "id,image,u,v,su\ng1,a,1,2,-1\n");
  EXPECT_INPUT_ERROR(ReadObservations(p), "'su'", "positive");
  Write(p, "");
  EXPECT_INPUT_ERROR(ReadObservations(p), "empty");
  EXPECT_INPUT_ERROR(ReadObservations(dir.Path("missing.csv")), "missing.csv");
}

}  // namespace
}  // namespace dimkit::io
