# Benchmarks for pickplace::tasks: the sorting run over seeded twin scenes (a benchmark command).
pickplace_add_benchmark(NAME sort_benchmark SOURCES sort_benchmark.cc
                        DEPS pickplace::tasks pickplace::sim CLI11::CLI11 fmt::fmt
                        nlohmann_json::nlohmann_json)
# Following a moving ball over seeded twin runs, against the seed's approach (a benchmark command).
pickplace_add_benchmark(NAME track_benchmark SOURCES track_benchmark.cc
                        DEPS pickplace::tasks pickplace::sim CLI11::CLI11 fmt::fmt
                        nlohmann_json::nlohmann_json)
