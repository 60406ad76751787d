// Small pieces the subcommands' reports and result files share: the angle branch of an
// estimated EOP, medians, and the dissertation's Table 3.2 layout (EOP per camera, value over its
// +- sigma, optionally against a reference).
#ifndef COLLINEAR_APPS_REPORT_H_
#define COLLINEAR_APPS_REPORT_H_

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/types.h"

namespace collinear {
namespace apps {

// The same rotation as `estimate`, written with the angles nearest to `reference`: the triple
// (omega, phi, kappa) and (omega + pi, pi - phi, kappa + pi) give the same M (Eq. 2.2.1), and each
// angle is free modulo 2 pi. The dissertation's Table 3.2 prints, e.g., phi = -2.14 rad, outside
// the [-pi/2, pi/2] the resection returns. Positions are copied unchanged. The sigmas of the
// angles are the same on either branch.
Eop NearestAngleBranch(const Eop& estimate, const Eop& reference);

// The EOP sigmas sqrt(diag(covariance)) of a 6x6 dispersion in EopIndex order.
Eop EopSigmas(const Eigen::Matrix<double, 6, 6>& covariance);

// Median of the values (NaN when empty).
double Median(std::vector<double> values);

// One camera's column of a Table 3.2-shaped report.
struct EopColumn {
  std::string camera;
  Eop estimate;
  Eop sigma;
  std::optional<Eop> reference;  // truth or the rig's value; adds rows reference, error, error/sigma
};

// Prints, per EOP parameter, the rows "estimate", "+-sigma" and, when a column has a reference,
// "<reference_label>", "error", "error/sigma", one column per camera (angles in rad to 8
// decimals, positions in m to 5, as Table 3.2 prints them; errors in mrad and mm).
void PrintEopTable(std::ostream& out,
                   const std::vector<EopColumn>& columns,
                   const std::string& reference_label);

// printf-style formatting into a std::string.
std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));

}  // namespace apps
}  // namespace collinear

#endif  // COLLINEAR_APPS_REPORT_H_
