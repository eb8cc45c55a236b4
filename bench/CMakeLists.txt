# Benchmarks: run by hand (not by ctest); each prints medians, a peer's figure and peak memory.
dimkit_add_bench(las_read_bench SRCS las_read_bench.cc DEPS dimkit_io)
