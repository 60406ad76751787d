// The dissertation's photogrammetric camera model as small templates on the scalar type, so that
// the same code serves double and ceres::Jet (automatic differentiation) alike.
//
// Frames and units (see ../shared/seed/equations.md):
//   object space      local survey frame, metres
//   photo (x, y)      millimetres in the image plane, origin at the image centre, y up
//   image (c, r)      pixels, column and row, origin at the top-left pixel, r down
//
// Parameter blocks, in this order everywhere (Ceres blocks, LESS columns, files):
//   iop[9] = {f, xo, yo, k1, k2, k3, p1, p2, p3}   mm, mm, mm, mm^-2, mm^-4, mm^-6, mm^-1, mm^-1,
//   mm^-2 eop[6] = {omega, phi, kappa, XL, YL, ZL}       rad, rad, rad, m, m, m point[3] = {X, Y,
//   Z}                           m
//
// Lens correction (Eq. 2.16-2.18) is a function of the *measured* photo coordinates: measured ->
// ideal is direct (CorrectPhoto), ideal -> measured needs the inverse (DistortPhoto, Newton).
#ifndef COLLINEAR_ESTIMATION_CAMERA_MODEL_H_
#define COLLINEAR_ESTIMATION_CAMERA_MODEL_H_

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <type_traits>

namespace collinear {

enum IopIndex : int {
  kIopF = 0,
  kIopXo,
  kIopYo,
  kIopK1,
  kIopK2,
  kIopK3,
  kIopP1,
  kIopP2,
  kIopP3,
  kNumIop
};

enum EopIndex : int { kEopOmega = 0, kEopPhi, kEopKappa, kEopXL, kEopYL, kEopZL, kNumEop };

namespace internal {
// The scalar (value) part of a double or a ceres::Jet, for convergence tests inside templates.
inline double ScalarPart(double v) { return v; }
template <typename JetT>
inline double ScalarPart(const JetT& v) {
  return v.a;
}
}  // namespace internal

// M = R3(kappa) R2(phi) R1(omega), rotating object-frame vectors into the photo frame (2.2.1).
template <typename T>
inline Eigen::Matrix<T, 3, 3> RotationMatrix(const T& omega, const T& phi, const T& kappa) {
  using std::cos;
  using std::sin;
  const T so = sin(omega), co = cos(omega);
  const T sp = sin(phi), cp = cos(phi);
  const T sk = sin(kappa), ck = cos(kappa);
  Eigen::Matrix<T, 3, 3> m;
  m(0, 0) = cp * ck;
  m(0, 1) = so * sp * ck + co * sk;
  m(0, 2) = -co * sp * ck + so * sk;
  m(1, 0) = -cp * sk;
  m(1, 1) = -so * sp * sk + co * ck;
  m(1, 2) = co * sp * sk + so * ck;
  m(2, 0) = sp;
  m(2, 1) = -so * cp;
  m(2, 2) = co * cp;
  return m;
}

// (r, s, q) of Eq. 2.9: the point relative to the perspective centre, in the photo frame.
// q < 0 for a point in front of the camera.
template <typename T>
inline Eigen::Matrix<T, 3, 1> PointInPhotoFrame(const Eigen::Matrix<T, 3, 3>& m,
                                                const T* eop,
                                                const T* point) {
  const Eigen::Matrix<T, 3, 1> d(point[0] - eop[kEopXL], point[1] - eop[kEopYL],
                                 point[2] - eop[kEopZL]);
  return m * d;
}

// Ideal photo coordinates from (r, s, q): x = xo - f r / q, y = yo - f s / q (Eq. 2.9).
template <typename T>
inline void CollinearityPhoto(const T* iop, const Eigen::Matrix<T, 3, 1>& rsq, T* xy) {
  xy[0] = iop[kIopXo] - iop[kIopF] * rsq[0] / rsq[2];
  xy[1] = iop[kIopYo] - iop[kIopF] * rsq[1] / rsq[2];
}

// Ideal photo coordinates of an object point. Returns false when the point is not in front of the
// camera (q >= 0); xy is then left unchanged.
template <typename T>
inline bool ProjectIdeal(const T* iop, const T* eop, const T* point, T* xy) {
  const Eigen::Matrix<T, 3, 3> m = RotationMatrix(eop[kEopOmega], eop[kEopPhi], eop[kEopKappa]);
  const Eigen::Matrix<T, 3, 1> rsq = PointInPhotoFrame(m, eop, point);
  if (!(internal::ScalarPart(rsq[2]) < 0.0)) return false;
  CollinearityPhoto(iop, rsq, xy);
  return true;
}

// The lens correction (xr + xd, yr + yd) of Eq. 2.16-2.17 at *measured* photo coordinates, so that
// ideal = measured + correction (Eq. 2.18). The p3 factor is (1 + p3 rr); equations.md notes the
// printed (1 + p3^2 rr) as a slip.
template <typename T>
inline void LensCorrection(const T* iop, const T& x_mm, const T& y_mm, T* dx, T* dy) {
  const T xb = x_mm - iop[kIopXo];
  const T yb = y_mm - iop[kIopYo];
  const T xb2 = xb * xb, yb2 = yb * yb;
  const T rr = xb2 + yb2;
  const T radial = rr * (iop[kIopK1] + rr * (iop[kIopK2] + rr * iop[kIopK3]));
  const T tang = T(1.0) + iop[kIopP3] * rr;
  *dx = xb * radial + tang * (iop[kIopP1] * (T(3.0) * xb2 + yb2) + T(2.0) * iop[kIopP2] * xb * yb);
  *dy = yb * radial + tang * (iop[kIopP2] * (xb2 + T(3.0) * yb2) + T(2.0) * iop[kIopP1] * xb * yb);
}

// Measured -> ideal photo coordinates (left side of Eq. 2.18).
template <typename T>
inline void CorrectPhoto(const T* iop, const T* measured, T* ideal) {
  T dx, dy;
  LensCorrection(iop, measured[0], measured[1], &dx, &dy);
  ideal[0] = measured[0] + dx;
  ideal[1] = measured[1] + dy;
}

// The 2x2 Jacobian d(ideal)/d(measured) of CorrectPhoto, analytic (row-major: j[0] = dxi/dx,
// j[1] = dxi/dy, j[2] = dyi/dx, j[3] = dyi/dy).
template <typename T>
inline void CorrectPhotoJacobian(const T* iop, const T& x_mm, const T& y_mm, T* j) {
  const T xb = x_mm - iop[kIopXo];
  const T yb = y_mm - iop[kIopYo];
  const T xb2 = xb * xb, yb2 = yb * yb;
  const T rr = xb2 + yb2;
  const T k1 = iop[kIopK1], k2 = iop[kIopK2], k3 = iop[kIopK3];
  const T p1 = iop[kIopP1], p2 = iop[kIopP2], p3 = iop[kIopP3];
  const T radial = rr * (k1 + rr * (k2 + rr * k3));
  // d(radial)/d(rr), and d(rr)/dxb = 2 xb.
  const T dradial = k1 + rr * (T(2.0) * k2 + T(3.0) * rr * k3);
  const T tang = T(1.0) + p3 * rr;
  const T ux = p1 * (T(3.0) * xb2 + yb2) + T(2.0) * p2 * xb * yb;
  const T uy = p2 * (xb2 + T(3.0) * yb2) + T(2.0) * p1 * xb * yb;
  const T dux_dx = T(6.0) * p1 * xb + T(2.0) * p2 * yb;
  const T dux_dy = T(2.0) * p1 * yb + T(2.0) * p2 * xb;
  const T duy_dx = T(2.0) * p2 * xb + T(2.0) * p1 * yb;
  const T duy_dy = T(6.0) * p2 * yb + T(2.0) * p1 * xb;
  const T two_p3 = T(2.0) * p3;
  j[0] = T(1.0) + radial + xb * dradial * T(2.0) * xb + two_p3 * xb * ux + tang * dux_dx;
  j[1] = xb * dradial * T(2.0) * yb + two_p3 * yb * ux + tang * dux_dy;
  j[2] = yb * dradial * T(2.0) * xb + two_p3 * xb * uy + tang * duy_dx;
  j[3] = T(1.0) + radial + yb * dradial * T(2.0) * yb + two_p3 * yb * uy + tang * duy_dy;
}

// Ideal -> measured photo coordinates: solves CorrectPhoto(measured) = ideal by Newton's method.
//
// Start: one fixed-point step, measured_0 = ideal - correction(ideal), which removes the first-
// order part of the distortion and saves about one Newton iteration over starting at the ideal
// point (measured in camera_test.cc and benchmarks/bench_camera.cc); when that start is outside
// the domain or the Jacobian there is not positive, the ideal point itself, then the ideal point
// pulled radially inside the domain, then the principal point.
//
// Domain: iterates are kept inside the disc rr <= options.max_rr_mm2 about the principal point
// (measured coordinates) where the Jacobian is positive: a Newton step that would leave it is
// halved until it does not. A solution outside the domain is therefore never returned; when the
// ideal point has no preimage inside it, the iteration stalls at the boundary and the function
// returns false (see Camera::DistortPhoto and the projection policy in camera.h). The default
// domain is the whole plane, with the positive-Jacobian test alone.
//
// Converged when a full (not halved) Newton step is below options.tolerance_mm on both axes. Works
// for ceres::Jet: decisions are taken on the scalar part and the derivatives follow the converged
// Newton step (the implicit-function derivative). *iterations, when given, receives the number of
// Newton steps taken.
struct DistortOptions {
  int max_iterations = 30;      // Newton steps
  double tolerance_mm = 1e-13;  // last full step below this on both axes, mm (3e-11 px)
  // The domain: squared radius about the principal point, measured coordinates, mm^2.
  double max_rr_mm2 = std::numeric_limits<double>::infinity();
  // Start from one fixed-point step (true) or from the ideal point (false, for comparison).
  bool fixed_point_start = true;
};

template <typename T>
inline bool DistortPhoto(const T* iop,
                         const T* ideal,
                         T* measured,
                         const DistortOptions& options = DistortOptions(),
                         int* iterations = nullptr) {
  const int max_iterations = options.max_iterations;
  const double tolerance_mm = options.tolerance_mm;
  const double max_rr_mm2 = options.max_rr_mm2;
  using internal::ScalarPart;
  const double xo = ScalarPart(iop[kIopXo]), yo = ScalarPart(iop[kIopYo]);
  // True when m is inside the domain and the Jacobian there is positive; *j receives it.
  auto admissible = [&](const T* m, T* j) {
    const double xb = ScalarPart(m[0]) - xo, yb = ScalarPart(m[1]) - yo;
    if (!(xb * xb + yb * yb <= max_rr_mm2)) return false;  // also rejects NaN
    CorrectPhotoJacobian(iop, m[0], m[1], j);
    return ScalarPart(j[0] * j[3] - j[1] * j[2]) > 0.0;
  };
  if (iterations != nullptr) *iterations = 0;
  T m[2];
  T j[4];
  {
    // Candidate starts, the first admissible one wins.
    T dx, dy;
    LensCorrection(iop, ideal[0], ideal[1], &dx, &dy);
    m[0] = ideal[0] - dx;
    m[1] = ideal[1] - dy;
    if (!options.fixed_point_start || !admissible(m, j)) {
      m[0] = ideal[0];
      m[1] = ideal[1];
      if (!admissible(m, j)) {
        // The ideal point pulled radially just inside the domain, then the principal point.
        const double rho = std::hypot(ScalarPart(ideal[0]) - xo, ScalarPart(ideal[1]) - yo);
        const double shrink = rho > 0.0 ? 0.999 * std::sqrt(max_rr_mm2) / rho : 0.0;
        m[0] = iop[kIopXo] + shrink * (ideal[0] - iop[kIopXo]);
        m[1] = iop[kIopYo] + shrink * (ideal[1] - iop[kIopYo]);
        if (!admissible(m, j)) {
          m[0] = iop[kIopXo];
          m[1] = iop[kIopYo];
          if (!admissible(m, j)) return false;
        }
      }
    }
  }
  double previous_step_mm = 0.0;  // the last full Newton step, 0 before the first
  for (int it = 0; it < max_iterations; ++it) {
    if (iterations != nullptr) *iterations = it + 1;
    T f[2];
    CorrectPhoto(iop, m, f);
    const T ex = f[0] - ideal[0];
    const T ey = f[1] - ideal[1];
    const T det = j[0] * j[3] - j[1] * j[2];
    const T step_x = (j[3] * ex - j[1] * ey) / det;
    const T step_y = (-j[2] * ex + j[0] * ey) / det;
    const double sx = ScalarPart(step_x), sy = ScalarPart(step_y);
    if (!std::isfinite(sx) || !std::isfinite(sy)) return false;
    double scale = 1.0;
    T next[2];
    T j_next[4];
    for (int halving = 0;; ++halving) {
      next[0] = m[0] - scale * step_x;
      next[1] = m[1] - scale * step_y;
      if (admissible(next, j_next)) break;
      if (halving == 40) return false;
      scale *= 0.5;
    }
    const double step_mm = scale * std::max(std::abs(sx), std::abs(sy));
    bool small = step_mm < tolerance_mm;
    // A halved step that is already tiny means the iteration is pinned at the domain boundary.
    if (small && scale < 1.0) return false;
    // Doubles stop one iteration early when the quadratic convergence seen so far predicts the
    // next step below tolerance_mm/10: |s_k+1| ~ K |s_k|^2 with K = |s_k| / |s_k-1|^2. Jets take
    // that last step, which makes their derivative part exact too.
    if constexpr (std::is_same_v<T, double>) {
      if (!small && scale == 1.0 && previous_step_mm > 0.0 && step_mm < 1e-3 * previous_step_mm) {
        const double k = step_mm / (previous_step_mm * previous_step_mm);
        small = 10.0 * k * step_mm * step_mm < tolerance_mm;
      }
    }
    previous_step_mm = scale == 1.0 ? step_mm : 0.0;
    m[0] = next[0];
    m[1] = next[1];
    for (int k = 0; k < 4; ++k) j[k] = j_next[k];
    if (small) {
      measured[0] = m[0];
      measured[1] = m[1];
      return true;
    }
  }
  return false;
}

// The b-coefficients (Eq. 2.12): the analytic partial derivatives of the ideal photo coordinates
// (xo - f r/q, yo - f s/q) with respect to the EOP {omega, phi, kappa, XL, YL, ZL} and the object
// point {XA, YA, ZA}. Row-major 2x6 and 2x3. Either output may be null. Returns false when the
// point is not in front of the camera. With the printed slip of b22 corrected (equations.md).
template <typename T>
inline bool CollinearityJacobian(const T* iop,
                                 const T* eop,
                                 const Eigen::Matrix<T, 3, 3>& m,
                                 const T* point,
                                 T* d_eop,
                                 T* d_point) {
  using std::cos;
  using std::sin;
  const T dX = point[0] - eop[kEopXL];
  const T dY = point[1] - eop[kEopYL];
  const T dZ = point[2] - eop[kEopZL];
  const T r = m(0, 0) * dX + m(0, 1) * dY + m(0, 2) * dZ;
  const T s = m(1, 0) * dX + m(1, 1) * dY + m(1, 2) * dZ;
  const T q = m(2, 0) * dX + m(2, 1) * dY + m(2, 2) * dZ;
  if (!(internal::ScalarPart(q) < 0.0)) return false;
  const T f = iop[kIopF];
  const T fq2 = f / (q * q);
  // b14..b16, b24..b26: derivatives with respect to the object point.
  const T b14 = fq2 * (r * m(2, 0) - q * m(0, 0));
  const T b15 = fq2 * (r * m(2, 1) - q * m(0, 1));
  const T b16 = fq2 * (r * m(2, 2) - q * m(0, 2));
  const T b24 = fq2 * (s * m(2, 0) - q * m(1, 0));
  const T b25 = fq2 * (s * m(2, 1) - q * m(1, 1));
  const T b26 = fq2 * (s * m(2, 2) - q * m(1, 2));
  if (d_point != nullptr) {
    d_point[0] = b14;
    d_point[1] = b15;
    d_point[2] = b16;
    d_point[3] = b24;
    d_point[4] = b25;
    d_point[5] = b26;
  }
  if (d_eop != nullptr) {
    // Partials of (r, s, q) with respect to omega: row i of M goes to (0, -m_i3, m_i2).
    const T dr_o = -m(0, 2) * dY + m(0, 1) * dZ;
    const T ds_o = -m(1, 2) * dY + m(1, 1) * dZ;
    const T dq_o = -m(2, 2) * dY + m(2, 1) * dZ;
    // With respect to phi, from the explicit elements of M.
    const T omega = eop[kEopOmega], phi = eop[kEopPhi], kappa = eop[kEopKappa];
    const T so = sin(omega), co = cos(omega), sp = sin(phi), cp = cos(phi);
    const T sk = sin(kappa), ck = cos(kappa);
    const T dr_p = -sp * ck * dX + so * cp * ck * dY - co * cp * ck * dZ;
    const T ds_p = sp * sk * dX - so * cp * sk * dY + co * cp * sk * dZ;
    const T dq_p = cp * dX + so * sp * dY - co * sp * dZ;
    d_eop[0] = fq2 * (r * dq_o - q * dr_o);  // b11
    d_eop[1] = fq2 * (r * dq_p - q * dr_p);  // b12
    d_eop[2] = -f * s / q;                   // b13
    d_eop[3] = -b14;
    d_eop[4] = -b15;
    d_eop[5] = -b16;
    d_eop[6] = fq2 * (s * dq_o - q * ds_o);  // b21
    d_eop[7] = fq2 * (s * dq_p - q * ds_p);  // b22
    d_eop[8] = f * r / q;                    // b23
    d_eop[9] = -b24;
    d_eop[10] = -b25;
    d_eop[11] = -b26;
  }
  return true;
}

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_CAMERA_MODEL_H_
