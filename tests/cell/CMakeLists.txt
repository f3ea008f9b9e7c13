# Tests for pickplace::cell: the board, the work-cell file and the cell's solids.
pickplace_add_test(NAME board_test SOURCES board_test.cc DEPS pickplace::cell)
pickplace_add_test(NAME work_cell_test SOURCES work_cell_test.cc DEPS pickplace::cell)
pickplace_add_test(NAME cell_solids_test SOURCES cell_solids_test.cc DEPS pickplace::cell)
