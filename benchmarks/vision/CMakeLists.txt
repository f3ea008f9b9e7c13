# Benchmarks for pickplace::vision (pickplace_add_benchmark calls).
pickplace_add_benchmark(NAME detection_evaluation SOURCES detection_evaluation.cc
                        DEPS pickplace::vision pickplace::sim CLI11::CLI11 fmt::fmt)
pickplace_add_benchmark(NAME ball_detector_benchmark SOURCES ball_detector_benchmark.cc
                        DEPS pickplace::vision pickplace::sim pickplace::calib benchmark::benchmark)
