# Benchmarks for pickplace::tasks: the sorting run over seeded twin scenes (a benchmark command).
pickplace_add_benchmark(NAME sort_benchmark SOURCES sort_benchmark.cc
                        DEPS pickplace::tasks pickplace::sim CLI11::CLI11 fmt::fmt
                        nlohmann_json::nlohmann_json)
