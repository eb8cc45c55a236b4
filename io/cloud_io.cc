#include "io/cloud_io.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "io/atomic_file.h"
#include "io/pcd.h"
#include "io/las.h"

namespace dimkit::io {
namespace {

// ASCII x y z per line, '#' starts a comment; extra columns are ignored.
class XyzStream : public PointStream {
 public:
  explicit XyzStream(const std::string& path) : path_(path), in_(path) {
    DIMKIT_REQUIRE(in_.good(), path, ": cannot open (missing or unreadable)");
  }
  std::string Name() const override { return path_; }

  bool Next(size_t max_points, PointChunk* chunk) override {
    chunk->Clear();
    std::string line;
    while (chunk->Size() < max_points && std::getline(in_, line)) {
      ++line_no_;
      const size_t hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      double v[3];
      const char* p = line.data();
      const char* end = line.data() + line.size();
      int got = 0;
      for (; got < 3; ++got) {
        while (p < end && (*p == ' ' || *p == '\t' || *p == ',' || *p == '\r')) ++p;
        if (p == end) break;
        const auto r = std::from_chars(p, end, v[got]);
        DIMKIT_REQUIRE(r.ec == std::errc(), path_, ": line ", line_no_, ": column ", got + 1,
                       ": expected a number, got '", std::string(p, std::min(end, p + 20)), "'");
        p = r.ptr;
      }
      if (got == 0) continue;  // blank or comment line
      DIMKIT_REQUIRE(got == 3, path_, ": line ", line_no_, ": expected 'x y z', got ", got,
                     " number(s)");
      chunk->PushBack(v[0], v[1], v[2]);
    }
    return chunk->Size() > 0;
  }

 private:
  std::string path_;
  std::ifstream in_;
  size_t line_no_ = 0;
};

// Owns an in-memory cloud and streams it.
class OwnedCloudStream : public PointStream {
 public:
  OwnedCloudStream(PointCloud cloud, std::string name)
      : cloud_(std::move(cloud)), inner_(&cloud_, name), name_(std::move(name)) {}
  bool Next(size_t max_points, PointChunk* chunk) override { return inner_.Next(max_points, chunk); }
  int64_t ExpectedCount() const override { return static_cast<int64_t>(cloud_.Size()); }
  std::string Name() const override { return name_; }

 private:
  PointCloud cloud_;
  MemoryPointStream inner_;
  std::string name_;
};

// Several files as one stream. Every file is opened (and its header checked) up front, but LAS
// and LAZ files are then closed and reopened one at a time as the stream reaches them, so that a
// block of thousands of tiles holds one reader, not thousands (PLY/PCD, loaded whole by PCL,
// stay as loaded).
class ConcatStream : public PointStream {
 public:
  explicit ConcatStream(const std::vector<std::string>& paths) {
    for (const std::string& p : paths) {
      Part part{p, OpenPointStream(p), -1};
      part.count = part.open->ExpectedCount();
      if (CloudFormatOf(p) == CloudFormat::kLas) part.open.reset();
      parts_.push_back(std::move(part));
    }
  }
  bool Next(size_t max_points, PointChunk* chunk) override {
    while (current_ < parts_.size()) {
      Part& part = parts_[current_];
      if (!part.open) part.open = OpenPointStream(part.path);
      if (part.open->Next(max_points, chunk)) return true;
      part.open.reset();
      ++current_;
    }
    chunk->Clear();
    return false;
  }
  int64_t ExpectedCount() const override {
    int64_t total = 0;
    for (const Part& p : parts_) {
      if (p.count < 0) return -1;
      total += p.count;
    }
    return total;
  }
  std::string Name() const override { return parts_.empty() ? "none" : parts_.front().path; }

 private:
  struct Part {
    std::string path;
    std::unique_ptr<PointStream> open;
    int64_t count;
  };
  std::vector<Part> parts_;
  size_t current_ = 0;
};

}  // namespace

std::unique_ptr<PointStream> OpenPointStreams(const std::vector<std::string>& paths) {
  return std::make_unique<ConcatStream>(paths);
}

CloudHeader ReadCloudHeader(const std::string& path) {
  if (CloudFormatOf(path) != CloudFormat::kLas) return {};
  const LasReader r(path, 1);
  const LasHeader& h = r.Header();
  return {std::array<double, 6>{h.min[0], h.min[1], h.min[2], h.max[0], h.max[1], h.max[2]},
          int64_t(h.point_count)};
}

std::vector<std::string> CloudFilesIn(const std::string& folder) {
  DIMKIT_REQUIRE(std::filesystem::is_directory(folder), folder, ": not a folder");
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(folder)) {
    const std::string ext = LowerExtension(e.path().string());
    if (e.is_regular_file() && (ext == ".las" || ext == ".laz" || ext == ".ply" || ext == ".pcd" || ext == ".xyz"))
      files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

CloudFormat CloudFormatOf(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".las" || ext == ".laz") return CloudFormat::kLas;  // LasReader decodes LAZ
  if (ext == ".ply") return CloudFormat::kPly;
  if (ext == ".pcd") return CloudFormat::kPcd;
  if (ext == ".xyz" || ext == ".txt") return CloudFormat::kXyz;
  throw InputError(StrCat(path, ": unknown point cloud extension '", ext,
                          "' (expected .las, .laz, .ply, .pcd or .xyz)"));
}

std::unique_ptr<PointStream> OpenPointStream(const std::string& path) {
  const CloudFormat format = CloudFormatOf(path);
  DIMKIT_REQUIRE(std::filesystem::exists(path), path, ": no such file");
  switch (format) {
    case CloudFormat::kLas: return std::make_unique<LasReader>(path);
    case CloudFormat::kXyz: return std::make_unique<XyzStream>(path);
    case CloudFormat::kPcd: return std::make_unique<OwnedCloudStream>(ReadPcd(path), path);
    default: return std::make_unique<OwnedCloudStream>(ReadPclCloud(path, format), path);
  }
}

PointCloud ReadPointCloud(const std::string& path) {
  auto stream = OpenPointStream(path);
  PointCloud cloud;
  if (stream->ExpectedCount() > 0) cloud.Reserve(static_cast<size_t>(stream->ExpectedCount()));
  PointChunk chunk;
  while (stream->Next(1 << 20, &chunk)) cloud.Append(chunk);
  return cloud;
}

void WritePointCloud(const std::string& path, const PointCloud& cloud) {
  const CloudFormat format = CloudFormatOf(path);
  switch (format) {
    case CloudFormat::kLas: WriteLas(path, cloud); return;
    case CloudFormat::kXyz: {
      AtomicOutput out(path);
      {
        std::FILE* f = std::fopen(out.TempPath().c_str(), "w");
        DIMKIT_REQUIRE(f != nullptr, path, ": cannot open for writing");
        for (size_t i = 0; i < cloud.Size(); ++i)
          std::fprintf(f, "%.3f %.3f %.3f\n", cloud.x[i], cloud.y[i], cloud.z[i]);
        const bool ok = std::fclose(f) == 0;
        if (!ok) throw Error(StrCat(path, ": write failed"));
      }
      out.Commit();
      return;
    }
    default: WritePclCloud(path, cloud, format);
  }
}

}  // namespace dimkit::io
