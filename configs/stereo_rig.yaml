# The dissertation's stereo rig: CAM4 and CAM5 on a square beam, baseline 0.7091 m
# (Lee 2014, section 4.3.1). IOP: Table 4.1; EOP: Table 4.2 with the printed sigmas.
# Values exactly as printed. Units as in room_rig.yaml. Image size and pixel size as the room
# cameras (the text gives 0.0035 mm pixels; the sensor is the same 1292 x 964 model).
cameras:
  - name: CAM4
    image_size: [1292, 964]
    pixel_size_mm: 0.0035
    iop: {f: 4.5495, xo: 3.5011e-2, yo: 4.4867e-2, k1: 1.4883e-2, k2: 3.6041e-4, k3: -1.0829e-6, p1: -1.4092e-4, p2: 3.1624e-6}
    eop: {omega: -1.54878322, phi: 1.83223519, kappa: -3.14326051, XL: 148.93574, YL: 245.67864, ZL: 351.23461}
    eop_sigma: {omega: 0.00330527, phi: 0.00052720, kappa: 0.00338112, XL: 0.00074, YL: 0.00174, ZL: 0.00273}
  - name: CAM5
    image_size: [1292, 964]
    pixel_size_mm: 0.0035
    iop: {f: 4.6224, xo: 8.9037e-3, yo: 2.1558e-2, k1: 1.5694e-2, k2: 2.0851e-4, k3: 9.9868e-6, p1: -2.4110e-4, p2: -9.7042e-5}
    eop: {omega: -1.43827898, phi: 1.65302810, kappa: -3.24801353, XL: 149.08220, YL: 246.37230, ZL: 351.24961}
    eop_sigma: {omega: 0.01054644, phi: 0.00051742, kappa: 0.01058512, XL: 0.00051, YL: 0.00188, ZL: 0.00278}
