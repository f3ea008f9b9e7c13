version: 2
max_distance: 3.5
pixel_max_hue_distance: 4
pixel_lc_weight: 0.35
pixel_min_chroma_fraction: 0.55
min_chroma: 12
min_lightness: 20
unknown_min_chroma: 30
unknown_min_lightness: 35
classes:
  - name: red
    display_rgb: [255, 40, 40]
    shades:
      - {name: dull, lch: [41.6, 51.6, 16.8], sigma: [10, 8, 7]}
      - {name: twin, lch: [57.0, 72.0, 29.6], sigma: [10, 8, 6]}
  - name: orange
    display_rgb: [255, 150, 0]
    shades:
      - {name: real, lch: [78.4, 67.9, 54.5], sigma: [10, 8, 6]}
      - {name: twin, lch: [76.0, 68.6, 63.2], sigma: [10, 8, 6]}
  - name: yellow
    display_rgb: [255, 240, 0]
    shades:
      - {name: pale, lch: [93.3, 67.7, 91.7], sigma: [10, 8, 5]}
      - {name: twin, lch: [96.4, 77.5, 97.8], sigma: [10, 8, 4]}
  - name: green
    display_rgb: [0, 220, 60]
    shades:
      - {name: lime, lch: [79.3, 59.8, 109.5], sigma: [10, 8, 5]}
      - {name: leaf, lch: [43.4, 23.6, 174.6], sigma: [10, 8, 8]}
      - {name: twin, lch: [72.6, 62.4, 141.8], sigma: [10, 8, 8]}
  - name: blue
    display_rgb: [40, 120, 255]
    shades:
      - {name: twin, lch: [52.3, 64.7, 289.3], sigma: [10, 8, 8]}
  - name: purple
    display_rgb: [200, 60, 255]
    shades:
      - {name: magenta, lch: [56.6, 58.2, 4.0], sigma: [10, 8, 5]}
      - {name: twin, lch: [52.6, 68.9, 319.1], sigma: [10, 8, 8]}
