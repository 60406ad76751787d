# room_rig.yaml with heavy radial distortion for the tracking-from-geometry experiments
# (issue 6 §3): every camera's k1 = 1.5e-2 mm^-2, k2 = 8e-4 mm^-4, k3 = 0 (the printed rig has
# k1 about 3e-3): at the image corner (r = 2.82 mm) k1 r^2 + k2 r^4 = 0.18, about 17% of the
# radius. Everything else as in room_rig.yaml (Tables 3.1, 3.2).
cameras:
  - name: CAM0
    image_size: [1292, 964]
    pixel_size_mm: 0.0035
    iop: {f: 4.9793, xo: 3.1983e-2, yo: -3.8755e-3, k1: 1.5e-2, k2: 8.0e-4, k3: 0.0, p1: 1.7749e-4, p2: -8.3384e-5}
    eop: {omega: 4.31663518, phi: -2.14026551, kappa: 5.95115813, XL: 146.87357, YL: 244.74934, ZL: 352.28108}
    eop_sigma: {omega: 0.00101515, phi: 0.00061101, kappa: 0.00067409, XL: 0.00132, YL: 0.00444, ZL: 0.00311}
  - name: CAM1
    image_size: [1292, 964]
    pixel_size_mm: 0.0035
    iop: {f: 4.9987, xo: -1.1360e-1, yo: 5.9029e-2, k1: 1.5e-2, k2: 8.0e-4, k3: 0.0, p1: 5.5350e-4, p2: -8.5702e-5}
    eop: {omega: 5.07830736, phi: -1.09497969, kappa: 6.60946182, XL: 146.88154, YL: 248.34611, ZL: 352.28016}
    eop_sigma: {omega: 0.00144354, phi: 0.00112015, kappa: 0.00122208, XL: 0.00244, YL: 0.00774, ZL: 0.00428}
  - name: CAM2
    image_size: [1292, 964]
    pixel_size_mm: 0.0035
    iop: {f: 4.9712, xo: 7.1858e-2, yo: 5.4991e-2, k1: 1.5e-2, k2: 8.0e-4, k3: 0.0, p1: -9.3139e-5, p2: -5.6447e-5}
    eop: {omega: 5.17328518, phi: 1.11721326, kappa: -6.7088436, XL: 152.77997, YL: 248.35717, ZL: 352.27812}
    eop_sigma: {omega: 0.00145738, phi: 0.00095071, kappa: 0.00129988, XL: 0.00242, YL: 0.00677, ZL: 0.00402}
  - name: CAM3
    image_size: [1292, 964]
    pixel_size_mm: 0.0035
    iop: {f: 5.0872, xo: -3.2459e-2, yo: -3.1969e-2, k1: 1.5e-2, k2: 8.0e-4, k3: 0.0, p1: 2.2295e-4, p2: -5.7827e-5}
    eop: {omega: 4.53375784, phi: 2.23444908, kappa: -6.07571915, XL: 152.83557, YL: 244.11397, ZL: 352.29473}
    eop_sigma: {omega: 0.00095651, phi: 0.00077702, kappa: 0.00057485, XL: 0.00216, YL: 0.00539, ZL: 0.00379}
