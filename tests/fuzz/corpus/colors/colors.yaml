# Ball colour classes for `pickplace detect`, `locate` and `sort` (vision/color_classes.h).
# Colours are judged after white balance (the board's white squares, else the image's brightest
# neutral pixels, become the white reference) in CIELAB lightness-chroma-hue: L 100 is the white
# paper, C is chroma, h the hue angle in degrees (red ~20, orange ~55, yellow ~90, lime ~110,
# green ~140, blue ~290, violet ~320, magenta ~0). Each class has shades: a centre (lch) and robust
# spreads (sigma: 1.4826 x the median absolute deviation of the ball pixels). A ball matches the
# nearest shade when it is within max_distance sigmas (root sum of squares over L, C, h), else it
# is reported as `unknown`. `pickplace colors learn` writes files of this form from labelled
# frames of your own lab.
#
# Where the numbers come from:
# - "real" shades: `pickplace colors learn` on ../shared/datasets/real-balls (truth.yaml labels;
#   dull red, orange, pale yellow and lime green from the team18 and mhb frames, magenta from the
#   kohmeik frame, leaf green from the terracris frame). The learned spreads of one lab's few balls
#   are small (L 6, C 6-7, h 4-7 at the learner's floors), so the spreads here are widened to what
#   other cameras and lights move a colour: L 10, C 8, h 5 where a neighbouring class is close
#   (yellow at 92 and lime at 110 degrees, magenta at 4 and dull red at 17), else 7-8.
# - "twin" shades: `detection_evaluation --learn-colors` (default draws) on the twin's saturated balls
#   (sim::Appearance::balls: the plastic of other labs' balls), spreads widened alike. The twin
#   renders the real shades too (Appearance::ball_variants: reflectances fitted so that the
#   twin's white-balanced ball pixels give back the real shades within 1-3 units).
#   Blue has no real ball on a board in the shared frames, so only the twin's.
# - Thresholds: min_chroma 12 and min_lightness 20 keep paper, ink and the arm out (the 60 real
#   calibration images' black squares read L 8-26, C 35-49, h ~303 after white balance: too dark);
#   pixel_min_chroma_fraction 0.55 keeps the table's wood (C 27-41 on the real frames, 30 on the
#   twin) out of orange and red; unknown_min_chroma 30 and unknown_min_lightness 35 keep greyish
#   and dark clutter from being reported as balls of unknown colour.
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
      - {name: dull, lch: [41.6, 51.6, 16.8], sigma: [10, 8, 7]}     # real: team18
      - {name: twin, lch: [57.0, 72.0, 29.6], sigma: [10, 8, 6]}
  - name: orange
    display_rgb: [255, 150, 0]
    shades:
      - {name: real, lch: [79.4, 69.6, 55.0], sigma: [10, 8, 6]}     # real: team18, mhb
      - {name: twin, lch: [76.0, 68.6, 63.2], sigma: [10, 8, 6]}
  - name: yellow
    display_rgb: [255, 240, 0]
    shades:
      - {name: pale, lch: [94.6, 68.5, 91.9], sigma: [10, 8, 5]}     # real: team18, mhb
      - {name: twin, lch: [96.4, 77.5, 97.8], sigma: [10, 8, 4]}
  - name: green
    display_rgb: [0, 220, 60]
    shades:
      - {name: lime, lch: [79.3, 59.8, 109.5], sigma: [10, 8, 5]}    # real: team18, mhb
      - {name: leaf, lch: [43.4, 23.6, 174.6], sigma: [10, 8, 8]}    # real: terracris
      - {name: twin, lch: [72.6, 62.4, 141.8], sigma: [10, 8, 8]}
  - name: blue
    display_rgb: [40, 120, 255]
    shades:
      - {name: twin, lch: [52.3, 64.7, 289.3], sigma: [10, 8, 8]}
  - name: purple
    display_rgb: [200, 60, 255]
    shades:
      - {name: magenta, lch: [56.6, 58.2, 4.0], sigma: [10, 8, 5]}   # real: kohmeik
      - {name: twin, lch: [52.6, 68.9, 319.1], sigma: [10, 8, 8]}
