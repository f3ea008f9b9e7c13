format: pickplace-dataset
version: 1
board: {squares_rows: 7, squares_cols: 10, square_mm: 25}
images: [{file: a.png}]
