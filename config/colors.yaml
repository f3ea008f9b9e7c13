version: 2
max_distance: 3.5
pixel_max_hue_distance: 4
min_chroma: 12
unknown_min_chroma: 30
classes:
  - {name: red, display_rgb: [255, 40, 40], shades: [{name: twin, lch: [45, 60, 35], sigma: [12, 12, 8]}]}
  - {name: orange, display_rgb: [255, 150, 0], shades: [{name: twin, lch: [65, 70, 60], sigma: [12, 12, 8]}]}
  - {name: yellow, display_rgb: [255, 240, 0], shades: [{name: twin, lch: [80, 75, 90], sigma: [12, 12, 8]}]}
  - {name: green, display_rgb: [0, 220, 60], shades: [{name: twin, lch: [55, 50, 135], sigma: [12, 12, 8]}]}
  - {name: blue, display_rgb: [40, 120, 255], shades: [{name: twin, lch: [35, 50, 280], sigma: [12, 12, 8]}]}
  - {name: purple, display_rgb: [200, 60, 255], shades: [{name: twin, lch: [35, 50, 320], sigma: [12, 12, 8]}]}
