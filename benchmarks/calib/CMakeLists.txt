# Benchmarks for pickplace::calib (pickplace_add_benchmark calls).
pickplace_add_benchmark(NAME camera_models_benchmark SOURCES camera_models_benchmark.cc
                        DEPS pickplace::calib benchmark::benchmark)
# corner detection and the calibration solver; calibration_table prints the accuracy and speed table
pickplace_add_benchmark(NAME corner_benchmark SOURCES corner_benchmark.cc
                        DEPS pickplace::sim pickplace::calib benchmark::benchmark)
pickplace_add_benchmark(NAME calibration_benchmark SOURCES calibration_benchmark.cc
                        DEPS pickplace::calib benchmark::benchmark)
pickplace_add_benchmark(NAME calibration_table SOURCES calibration_table.cc
                        DEPS pickplace::sim pickplace::calib nlohmann_json::nlohmann_json)
# registration, localization and the joint refinement; registration_table prints the localization table
pickplace_add_benchmark(NAME registration_table SOURCES registration_table.cc
                        DEPS pickplace::sim pickplace::vision CLI11::CLI11
                        nlohmann_json::nlohmann_json)
pickplace_add_benchmark(NAME registration_benchmark SOURCES registration_benchmark.cc
                        DEPS pickplace::sim pickplace::calib benchmark::benchmark)
