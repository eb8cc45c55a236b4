#include <cstdio>
#include "io/grey_io.h"
#include "matching/noise.h"
using namespace dimkit;
int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    io::GreyImages g;
    const RasterF r = g.Read(argv[i]);
    double m = 0, m2 = 0; for (float v : r.Vector()) { m += v; m2 += v * v; }
    m /= r.Size(); m2 = std::sqrt(m2 / r.Size() - m * m);
    std::printf("%6.2f  std %6.1f  %s\n", matching::EstimateNoiseSigma(r), m2, argv[i]);
  }
}
