// The radiometry pass (io/grey_io.h) on a large 12-bit-in-UInt16 image: the range from a
// decimated sample, then the whole image read and mapped to 0-255 float, against the floor of
// the same read without the radiometry (GDAL RasterIO to float) in the same run. Medians of
// `runs`, seconds per gigapixel.
//
//   build/bench/radiometry_bench [runs] [side_px]   (default 3 runs, 8000 x 8000)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include <gdal_priv.h>

#include "bench/bench_util.h"
#include "io/grey_io.h"
#include "io/raster_io.h"

using namespace dimkit;
using dimkit::bench::Median;

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 3;
  const int side = argc > 2 ? std::atoi(argv[2]) : 8000;
  const std::string path = (std::filesystem::temp_directory_path() / "dimkit_radiometry_bench.tif").string();
  io::EnsureGdal();
  {
    const char* opts[] = {"TILED=YES", nullptr};
    GDALDataset* d = GetGDALDriverManager()->GetDriverByName("GTiff")->Create(path.c_str(), side, side, 1, GDT_UInt16,
                                                                           const_cast<char**>(opts));
    std::vector<uint16_t> row(static_cast<size_t>(side));
    for (int y = 0; y < side; ++y) {
      for (int x = 0; x < side; ++x) row[size_t(x)] = uint16_t(300 + 900 * (0.5 + 0.5 * std::sin(0.05 * x + 0.031 * y)));
      if (d->GetRasterBand(1)->RasterIO(GF_Write, 0, y, side, 1, row.data(), side, 1, GDT_UInt16, 0, 0) != CE_None) return 1;
    }
    GDALClose(d);
  }
  const double gpx = double(side) * side / 1e9;
  std::vector<double> t_range, t_read, t_floor;
  for (int r = 0; r < runs; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    const GreyRange range = io::ReadGreyRange(path, {});
    t_range.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    t0 = std::chrono::steady_clock::now();
    const RasterF grey = io::ReadGrey(path, range);
    t_read.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    t0 = std::chrono::steady_clock::now();
    const RasterF plain = io::ReadFloatRaster(path);
    t_floor.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (r == 0)
      std::printf("range %.0f..%.0f (%s); grey[0] %.2f, plain[0] %.0f\n", range.min, range.max, range.source.c_str(),
                  grey.Data()[0], plain.Data()[0]);
  }
  std::printf("%d x %d UInt16 (%.3f Gpx), %d runs, medians:\n", side, side, gpx, runs);
  std::printf("  range from a decimated sample: %.3f s (%.2f s/Gpx)\n", Median(t_range), Median(t_range) / gpx);
  std::printf("  whole image read + mapped:     %.3f s (%.2f s/Gpx)\n", Median(t_read), Median(t_read) / gpx);
  std::printf("  peer, plain read to float:     %.3f s (%.2f s/Gpx); ratio %.2f\n", Median(t_floor),
              Median(t_floor) / gpx, Median(t_read) / Median(t_floor));
  std::filesystem::remove(path);
  return 0;
}
