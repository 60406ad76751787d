# Chapter 4's stereo experiment (Lee 2014, section 4.3, Figure 4.7): CAM4 and CAM5 of
# configs/stereo_rig.yaml look along -X at a marker on a textured book, which ends near
# (146.726, 246.223, 351.504), the last position of Table 4.4. The room is large enough for
# Table 4.3's line (140.0, 249.0, 352.0) -> (144.0, 245.5, 350.5).
rig: ../stereo_rig.yaml
frame_rate_hz: 10
light: {level: 1.0, ambient: 0.3}
room:
  min: [138.5, 243.0, 349.9]
  max: [149.6, 250.5, 353.2]
  walls: {albedo: [0.62, 0.60, 0.55], texture: noise, texture_scale_m: 0.15, texture_contrast: 0.35}
  floor: {albedo: [0.42, 0.38, 0.33], texture: noise, texture_scale_m: 0.05, texture_contrast: 0.5}
  ceiling: {albedo: [0.80, 0.80, 0.78], texture: noise, texture_scale_m: 0.3, texture_contrast: 0.15}
volume:
  min: [139.5, 244.2, 350.3]
  max: [147.5, 249.3, 352.5]
objects:
  - {type: box, name: desk, center: [146.4, 246.3, 350.28], half_size: [0.4, 0.8, 0.38], material: {albedo: [0.55, 0.45, 0.30], texture: noise, texture_scale_m: 0.03, texture_contrast: 0.5}}
  - {type: box, name: shelf, center: [139.0, 247.0, 350.9], half_size: [0.25, 1.0, 1.0], material: {albedo: [0.35, 0.22, 0.12], texture: noise, texture_scale_m: 0.04, texture_contrast: 0.4}}
  - {type: cylinder, name: lamp, base: [145.5, 244.2, 349.9], axis: [0, 0, 1], radius_m: 0.03, length_m: 1.6, material: {albedo: [0.20, 0.20, 0.20]}}
target:
  type: book
  size_m: [0.17, 0.24, 0.035]
  marker_radius_m: 0.03
  cover: {albedo: [0.55, 0.15, 0.12], texture: noise, texture_scale_m: 0.01, texture_contrast: 0.6}
