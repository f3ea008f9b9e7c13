# pickplace::cell: the work cell's vocabulary shared by every library: the board, the work cell
# (plate, bins, obstacles, camera placement, ball sizes), the shapes solids are made of and the
# one expansion of the cell into solids that the planner checks and the twin draws.
pickplace_add_library(NAME cell
  SOURCES
    src/board.cc
    src/cell_solids.cc
    src/shapes.cc
    src/work_cell.cc
  DEPS pickplace::camera pickplace::core Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)
