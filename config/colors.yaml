# Ball colour classes for `pickplace detect` (vision/color_classes.h). Colours are judged after
# white balance (the board's white squares become neutral grey), in HSV with hue in degrees
# (0 = red, 120 = green, 240 = blue) and saturation and value in [0, 1]. A hue range whose first
# value is larger than its second wraps through 0 (red). Hue ranges of different classes must not
# overlap. radius_mm is the ball's radius, used for the expected size in the image; display_rgb
# is the colour of the class's overlay drawings (0-255). The defaults were set from the
# white-balanced HSV of the twin's ball pixels (detection_evaluation --hsv-stats): hue boundaries
# halfway between neighbouring classes, saturation above the table's wood (up to 0.4 at orange and
# yellow hues), value above the black squares' noise.
# min_chroma (optional; default BallDetectorOptions::min_chroma) is the least median chroma of a
# ball's pixels: max - min of the white-balanced RGB as a fraction of the white squares' level. It
# rejects blobs of a class's hue that are too grey for a ball (the real images' black squares read
# as dark blue, wood and cables as dark red or orange). Each is halfway between the highest false
# candidate of the class in the 60 real calibration images (no balls; 0 where there is none) and
# the lowest twin ball of the class over 400 scenes, light 50-150% and tint +-15%
# (detection_evaluation --no-chroma, --real-images; seeds 20261213.. and 1..):
#   red 0.358 / 0.557, orange 0.347 / 0.673, yellow - / 0.631, green - / 0.346, blue 0.279 / 0.518,
#   purple - / 0.388.
version: 1
classes:
  - {name: red, hue_deg: [320, 16], min_saturation: 0.40, min_value: 0.30, min_chroma: 0.46, radius_mm: 10, display_rgb: [255, 40, 40]}
  - {name: orange, hue_deg: [16, 42], min_saturation: 0.45, min_value: 0.30, min_chroma: 0.51, radius_mm: 10, display_rgb: [255, 150, 0]}
  - {name: yellow, hue_deg: [42, 90], min_saturation: 0.45, min_value: 0.30, min_chroma: 0.32, radius_mm: 10, display_rgb: [255, 240, 0]}
  - {name: green, hue_deg: [90, 175], min_saturation: 0.30, min_value: 0.30, min_chroma: 0.17, radius_mm: 10, display_rgb: [0, 220, 60]}
  - {name: blue, hue_deg: [175, 254], min_saturation: 0.35, min_value: 0.30, min_chroma: 0.40, radius_mm: 10, display_rgb: [40, 120, 255]}
  - {name: purple, hue_deg: [254, 320], min_saturation: 0.30, min_value: 0.30, min_chroma: 0.19, radius_mm: 10, display_rgb: [200, 60, 255]}
