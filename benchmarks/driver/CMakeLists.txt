# Benchmarks for pickplace::driver (pickplace_add_benchmark calls): the codec, the UDP round trip
# and 500 Hz streaming against the simulated arm's server, and in-process execution on the
# simulated clock; see benchmarks/README.md.
pickplace_add_benchmark(NAME arm_link_benchmark SOURCES arm_link_benchmark.cc
  DEPS pickplace::sim pickplace::driver benchmark::benchmark)
