# Tracking from geometry, room experiment "occluded" (issue 6 §3): room.yaml with a thin pole
# (8 mm radius) carried across CAM3's line of sight to the target's start position (the random
# walk starts at the volume centre 149.85, 246.75, 351.4), 40% of the way from CAM3, moving
# 0.2 m sideways over the first 3 s: at the target's distance it looks 4 cm wide, less than the
# 5 cm chuck, so the target is partly occluded in CAM3 only, for a few frames. (CAM3 because
# with seed 3 the drill faces CAM1 and CAM3: CAM0 and CAM2 see the chuck's centre hidden by the
# drill itself in the first frames.)
rig: ../room_rig.yaml
frame_rate_hz: 10
light: {level: 1.0, ambient: 0.3}
room:
  min: [146.72, 243.96, 349.95]
  max: [152.99, 248.51, 352.45]
  walls: {albedo: [0.62, 0.60, 0.55], texture: noise, texture_scale_m: 0.15, texture_contrast: 0.35}
  floor: {albedo: [0.42, 0.38, 0.33], texture: noise, texture_scale_m: 0.05, texture_contrast: 0.5}
  ceiling: {albedo: [0.80, 0.80, 0.78], texture: noise, texture_scale_m: 0.3, texture_contrast: 0.15}
volume:
  min: [148.4, 245.2, 350.5]
  max: [151.3, 248.3, 352.3]
control_targets:
  radius_m: 0.025
  ring_radius_m: 0.05
  points:
    - {name: T01, X: 146.7210, Y: 244.4268, Z: 350.3483, normal: [1, 0, 0]}
    - {name: T02, X: 146.7210, Y: 244.3758, Z: 351.0718, normal: [1, 0, 0]}
    - {name: T03, X: 146.7210, Y: 244.4950, Z: 351.9197, normal: [1, 0, 0]}
    - {name: T04, X: 146.7210, Y: 245.4321, Z: 350.4061, normal: [1, 0, 0]}
    - {name: T05, X: 146.7210, Y: 245.3300, Z: 351.1080, normal: [1, 0, 0]}
    - {name: T06, X: 146.7210, Y: 245.4185, Z: 351.7908, normal: [1, 0, 0]}
    - {name: T07, X: 146.7210, Y: 246.4094, Z: 350.4249, normal: [1, 0, 0]}
    - {name: T08, X: 146.7210, Y: 246.3590, Z: 351.0267, normal: [1, 0, 0]}
    - {name: T09, X: 146.7210, Y: 246.3927, Z: 351.8130, normal: [1, 0, 0]}
    - {name: T10, X: 146.7210, Y: 247.3624, Z: 350.4268, normal: [1, 0, 0]}
    - {name: T11, X: 146.7210, Y: 247.3622, Z: 351.1263, normal: [1, 0, 0]}
    - {name: T12, X: 146.7210, Y: 247.3435, Z: 351.8913, normal: [1, 0, 0]}
    - {name: T13, X: 146.7210, Y: 248.2289, Z: 350.3294, normal: [1, 0, 0]}
    - {name: T14, X: 146.7210, Y: 248.3253, Z: 351.1661, normal: [1, 0, 0]}
    - {name: T15, X: 146.7210, Y: 248.2676, Z: 351.8185, normal: [1, 0, 0]}
    - {name: T16, X: 152.9890, Y: 244.4899, Z: 350.3580, normal: [-1, 0, 0]}
    - {name: T17, X: 152.9890, Y: 244.4001, Z: 351.1493, normal: [-1, 0, 0]}
    - {name: T18, X: 152.9890, Y: 244.5164, Z: 351.7731, normal: [-1, 0, 0]}
    - {name: T19, X: 152.9890, Y: 245.4103, Z: 350.3501, normal: [-1, 0, 0]}
    - {name: T20, X: 152.9890, Y: 245.3900, Z: 351.1668, normal: [-1, 0, 0]}
    - {name: T21, X: 152.9890, Y: 245.4295, Z: 351.8631, normal: [-1, 0, 0]}
    - {name: T22, X: 152.9890, Y: 246.3456, Z: 350.3802, normal: [-1, 0, 0]}
    - {name: T23, X: 152.9890, Y: 246.2853, Z: 351.1467, normal: [-1, 0, 0]}
    - {name: T24, X: 152.9890, Y: 246.3995, Z: 351.8370, normal: [-1, 0, 0]}
    - {name: T25, X: 152.9890, Y: 247.3550, Z: 350.3248, normal: [-1, 0, 0]}
    - {name: T26, X: 152.9890, Y: 247.2346, Z: 351.0841, normal: [-1, 0, 0]}
    - {name: T27, X: 152.9890, Y: 247.2822, Z: 351.8261, normal: [-1, 0, 0]}
    - {name: T28, X: 152.9890, Y: 248.2219, Z: 350.2851, normal: [-1, 0, 0]}
    - {name: T29, X: 152.9890, Y: 248.1977, Z: 351.1768, normal: [-1, 0, 0]}
    - {name: T30, X: 152.9890, Y: 248.2901, Z: 351.8074, normal: [-1, 0, 0]}
    - {name: T31, X: 147.3824, Y: 243.9610, Z: 350.3342, normal: [0, 1, 0]}
    - {name: T32, X: 147.3080, Y: 243.9610, Z: 351.0748, normal: [0, 1, 0]}
    - {name: T33, X: 147.4091, Y: 243.9610, Z: 351.8670, normal: [0, 1, 0]}
    - {name: T34, X: 148.4257, Y: 243.9610, Z: 350.3744, normal: [0, 1, 0]}
    - {name: T35, X: 148.3846, Y: 243.9610, Z: 351.1381, normal: [0, 1, 0]}
    - {name: T36, X: 148.4204, Y: 243.9610, Z: 351.8082, normal: [0, 1, 0]}
    - {name: T37, X: 149.3977, Y: 243.9610, Z: 350.4075, normal: [0, 1, 0]}
    - {name: T38, X: 149.4132, Y: 243.9610, Z: 351.0523, normal: [0, 1, 0]}
    - {name: T39, X: 149.4893, Y: 243.9610, Z: 351.7944, normal: [0, 1, 0]}
    - {name: T40, X: 150.4669, Y: 243.9610, Z: 350.3807, normal: [0, 1, 0]}
    - {name: T41, X: 150.5006, Y: 243.9610, Z: 351.1243, normal: [0, 1, 0]}
    - {name: T42, X: 150.5178, Y: 243.9610, Z: 351.8490, normal: [0, 1, 0]}
    - {name: T43, X: 151.5736, Y: 243.9610, Z: 350.3883, normal: [0, 1, 0]}
    - {name: T44, X: 151.5492, Y: 243.9610, Z: 351.0974, normal: [0, 1, 0]}
    - {name: T45, X: 151.4799, Y: 243.9610, Z: 351.8841, normal: [0, 1, 0]}
    - {name: T46, X: 152.6680, Y: 243.9610, Z: 350.4181, normal: [0, 1, 0]}
    - {name: T47, X: 152.5909, Y: 243.9610, Z: 351.1035, normal: [0, 1, 0]}
    - {name: T48, X: 152.5492, Y: 243.9610, Z: 351.7841, normal: [0, 1, 0]}
    - {name: T49, X: 147.3146, Y: 248.5090, Z: 350.2762, normal: [0, -1, 0]}
    - {name: T50, X: 147.3589, Y: 248.5090, Z: 351.0569, normal: [0, -1, 0]}
    - {name: T51, X: 147.3661, Y: 248.5090, Z: 351.7817, normal: [0, -1, 0]}
    - {name: T52, X: 148.3722, Y: 248.5090, Z: 350.2991, normal: [0, -1, 0]}
    - {name: T53, X: 148.3586, Y: 248.5090, Z: 351.0361, normal: [0, -1, 0]}
    - {name: T54, X: 148.3654, Y: 248.5090, Z: 351.8822, normal: [0, -1, 0]}
    - {name: T55, X: 149.4701, Y: 248.5090, Z: 350.3880, normal: [0, -1, 0]}
    - {name: T56, X: 149.4152, Y: 248.5090, Z: 351.0923, normal: [0, -1, 0]}
    - {name: T57, X: 149.3953, Y: 248.5090, Z: 351.8858, normal: [0, -1, 0]}
    - {name: T58, X: 150.5515, Y: 248.5090, Z: 350.4170, normal: [0, -1, 0]}
    - {name: T59, X: 150.4368, Y: 248.5090, Z: 351.1669, normal: [0, -1, 0]}
    - {name: T60, X: 150.5062, Y: 248.5090, Z: 351.8718, normal: [0, -1, 0]}
    - {name: T61, X: 151.5412, Y: 248.5090, Z: 350.3471, normal: [0, -1, 0]}
    - {name: T62, X: 151.6175, Y: 248.5090, Z: 351.0845, normal: [0, -1, 0]}
    - {name: T63, X: 151.5164, Y: 248.5090, Z: 351.8806, normal: [0, -1, 0]}
    - {name: T64, X: 152.6783, Y: 248.5090, Z: 350.3142, normal: [0, -1, 0]}
    - {name: T65, X: 152.5536, Y: 248.5090, Z: 351.0801, normal: [0, -1, 0]}
    - {name: T66, X: 152.5317, Y: 248.5090, Z: 351.7813, normal: [0, -1, 0]}
    - {name: T67, X: 148.0662, Y: 244.7565, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T68, X: 147.9348, Y: 245.8780, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T69, X: 147.9791, Y: 246.7574, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T70, X: 148.0438, Y: 247.7902, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T71, X: 149.2408, Y: 244.8516, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T72, X: 149.2649, Y: 245.8473, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T73, X: 149.3797, Y: 246.7267, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T74, X: 149.2957, Y: 247.8653, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T75, X: 150.5730, Y: 244.8100, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T76, X: 150.6655, Y: 245.7423, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T77, X: 150.6502, Y: 246.8282, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T78, X: 150.5978, Y: 247.8025, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T79, X: 151.9090, Y: 244.7938, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T80, X: 151.9657, Y: 245.8178, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T81, X: 151.9123, Y: 246.8093, Z: 349.9510, normal: [0, 0, 1]}
    - {name: T82, X: 151.9335, Y: 247.8365, Z: 349.9510, normal: [0, 0, 1]}
objects:
  - {type: box, name: cabinet, center: [152.63, 246.3, 350.85], half_size: [0.25, 0.45, 0.9], material: {albedo: [0.35, 0.22, 0.12], texture: noise, texture_scale_m: 0.04, texture_contrast: 0.4}}
  - {type: box, name: table, center: [149.8, 244.55, 350.32], half_size: [0.7, 0.35, 0.37], material: {albedo: [0.55, 0.45, 0.30], texture: noise, texture_scale_m: 0.03, texture_contrast: 0.5}}
  - {type: box, name: crate, center: [148.0, 247.9, 350.15], half_size: [0.25, 0.25, 0.2], yaw_deg: 20, material: {albedo: [0.60, 0.50, 0.35], texture: noise, texture_scale_m: 0.02, texture_contrast: 0.5}}
  - {type: cylinder, name: bin, base: [151.7, 247.95, 349.95], axis: [0, 0, 1], radius_m: 0.2, length_m: 0.5, material: {albedo: [0.15, 0.30, 0.55]}}
  - {type: box, name: cone_stand, center: [150.9, 247.9, 350.25], half_size: [0.1, 0.1, 0.3], material: {albedo: [0.30, 0.30, 0.32], texture: noise, texture_scale_m: 0.05, texture_contrast: 0.2}}
target:
  type: drill
  bwb_radius_m: 0.025     # striped chuck radius
  stripe_width_m: 0.02    # each of black, white, black
  bit_length_m: 0.30      # BWB centre to bit tip
  bit_radius_m: 0.008
  nose_length_m: 0.03
  body_radius_m: 0.045
  body_length_m: 0.22
  handle_length_m: 0.16
  body_color: [0.85, 0.62, 0.06]
cone_target: {apex: [150.9, 247.9, 350.67], height_m: 0.12, radius_m: 0.05}
mockup_positions:
  - {position: [149.2, 246.0, 351.0], direction: [1, 0.3, -0.2], roll_deg: 0}
  - {position: [150.6, 246.2, 351.4], direction: [-0.4, 1, 0], roll_deg: 20}
  - {position: [150.3, 247.6, 350.9], direction: [-1, -0.5, -0.3], roll_deg: -15}
  - {position: [149.0, 247.4, 351.8], direction: [0.6, -1, -0.1], roll_deg: 5}
occluders:
  - shape: {type: cylinder, name: pole, base: [151.575, 245.094, 351.437], axis: [0, 0, 1], radius_m: 0.008, length_m: 1.0, material: {albedo: [0.30, 0.30, 0.32]}}
    offset: [0.1324, 0.150, 0]
    period_s: 6
