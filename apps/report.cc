#include "apps/report.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>

#include "estimation/camera_model.h"

namespace collinear {
namespace apps {

namespace {
constexpr double kPi = 3.14159265358979323846;

// a + 2 pi k nearest to reference.
double WrapNear(double a, double reference) {
  return a + 2.0 * kPi * std::round((reference - a) / (2.0 * kPi));
}
}  // namespace

Eop NearestAngleBranch(const Eop& estimate, const Eop& reference) {
  const double o = estimate.omega(), p = estimate.phi(), k = estimate.kappa();
  const double candidates[2][3] = {{o, p, k}, {o + kPi, kPi - p, k + kPi}};
  Eop best = estimate;
  double best_distance = std::numeric_limits<double>::infinity();
  for (const auto& c : candidates) {
    Eop e = estimate;
    double distance = 0.0;
    for (int i = 0; i < 3; ++i) {
      e[i] = WrapNear(c[i], reference[i]);
      distance += (e[i] - reference[i]) * (e[i] - reference[i]);
    }
    if (distance < best_distance) {
      best_distance = distance;
      best = e;
    }
  }
  return best;
}

Eop EopSigmas(const Eigen::Matrix<double, 6, 6>& covariance) {
  Eop s;
  for (int i = 0; i < kNumEop; ++i) s[i] = std::sqrt(std::max(0.0, covariance(i, i)));
  return s;
}

double Median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  double m = values[mid];
  if (values.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(values.begin(), values.begin() + mid));
  }
  return m;
}

std::string Format(const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof(buf), format, args);
  va_end(args);
  return buf;
}

void PrintEopTable(std::ostream& out,
                   const std::vector<EopColumn>& columns,
                   const std::string& reference_label) {
  constexpr int kLabel = 22;
  constexpr int kCell = 15;
  bool any_reference = false;
  for (const EopColumn& c : columns) any_reference = any_reference || c.reference.has_value();
  auto row = [&](const std::string& label, auto cell) {
    out << Format("%-*s", kLabel, label.c_str());
    for (const EopColumn& c : columns) out << Format("%*s", kCell, cell(c).c_str());
    out << "\n";
  };
  row("EOP", [](const EopColumn& c) { return c.camera; });
  static const char* kUnits[kNumEop] = {"[rad]", "[rad]", "[rad]", "[m]", "[m]", "[m]"};
  for (int i = 0; i < kNumEop; ++i) {
    const bool angle = i < 3;
    const int decimals = angle ? 8 : 5;
    // Errors in mrad / mm, the scale of the sigmas.
    const char* error_unit = angle ? "[mrad]" : "[mm]";
    row(std::string(EopName(i)) + " " + kUnits[i],
        [&](const EopColumn& c) { return Format("%.*f", decimals, c.estimate[i]); });
    row("", [&](const EopColumn& c) { return Format("+-%.*f", decimals, c.sigma[i]); });
    if (!any_reference) continue;
    row("  " + reference_label, [&](const EopColumn& c) {
      return c.reference ? Format("%.*f", decimals, (*c.reference)[i]) : std::string("-");
    });
    row(std::string("  error ") + error_unit, [&](const EopColumn& c) {
      return c.reference ? Format("%+.3f", 1e3 * (c.estimate[i] - (*c.reference)[i]))
                         : std::string("-");
    });
    row("  error/sigma", [&](const EopColumn& c) {
      return c.reference ? Format("%+.2f", (c.estimate[i] - (*c.reference)[i]) / c.sigma[i])
                         : std::string("-");
    });
  }
}

}  // namespace apps
}  // namespace collinear
