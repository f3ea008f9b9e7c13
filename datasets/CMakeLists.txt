# pickplace::datasets: the dataset manifest (dataset.yaml), plain image folders, and the true lens
# of synthetic datasets. Format: datasets/README.md.
pickplace_add_library(NAME datasets
  SOURCES
    src/dataset.cc
    src/true_lens.cc
  DEPS pickplace::cell pickplace::camera pickplace::core ${OpenCV_LIBS}
  PRIVATE_DEPS fmt::fmt)
