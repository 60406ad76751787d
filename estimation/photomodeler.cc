#include "estimation/photomodeler.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "estimation/csv.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"

namespace collinear {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

// The export's lines, CRLF stripped, with 1-based numbers in messages.
class LineReader {
 public:
  explicit LineReader(const std::string& path) : path_(path) {
    std::ifstream in(path);
    if (!in) throw InputError(path, 0, "", "cannot open the file for reading");
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      lines_.push_back(line);
    }
  }
  const std::string& path() const { return path_; }
  bool AtEnd() const { return next_ >= lines_.size(); }
  // 1-based number of the line last returned.
  int line() const { return static_cast<int>(next_); }
  // The next line; throws a "truncated" InputError naming `what` at the end of the file.
  const std::string& Next(const std::string& what) {
    if (AtEnd()) {
      throw InputError(path_, static_cast<int>(lines_.size()), what,
                       "the file ends here (truncated): expected " + what);
    }
    return lines_[next_++];
  }
  bool PeekBlank() const { return AtEnd() || IsBlank(lines_[next_]); }
  static bool IsBlank(const std::string& s) {
    return std::all_of(s.begin(), s.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)); });
  }
  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw InputError(path_, line(), field, what);
  }

 private:
  std::string path_;
  std::vector<std::string> lines_;
  size_t next_ = 0;
};

std::vector<std::string> Tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string t; in >> t;) out.push_back(t);
  return out;
}

// Digits after the decimal point as printed ("0.00498" -> 5, "4.981e-3" -> 6, "0" -> 0).
int PrintedDecimals(const std::string& token) {
  const size_t e = token.find_first_of("eE");
  const std::string mantissa = token.substr(0, e);
  const size_t dot = mantissa.find('.');
  int decimals = dot == std::string::npos ? 0 : static_cast<int>(mantissa.size() - dot - 1);
  if (e != std::string::npos) decimals -= std::atoi(token.c_str() + e + 1);
  return std::max(decimals, 0);
}

// Parses the whitespace-separated fields of a line as finite numbers: exactly `count` of them (or
// count_alt, when not 0). Their printed decimals go to *decimals when given.
std::vector<double> Numbers(const LineReader& in,
                            const std::string& line,
                            const std::string& what,
                            size_t count,
                            size_t count_alt = 0,
                            std::vector<int>* decimals = nullptr) {
  const std::vector<std::string> t = Tokens(line);
  if (t.size() != count && (count_alt == 0 || t.size() != count_alt)) {
    std::ostringstream msg;
    msg << "expected " << count << (count_alt ? " or " + std::to_string(count_alt) : std::string())
        << " fields, found " << t.size();
    in.Fail(what, msg.str());
  }
  std::vector<double> v(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    if (!ParseFiniteDouble(t[i], &v[i])) {
      in.Fail(what + " field " + std::to_string(i + 1), "'" + t[i] + "' is not a finite number");
    }
    if (decimals) decimals->push_back(PrintedDecimals(t[i]));
  }
  return v;
}

int AsInt(const LineReader& in, double v, const std::string& what) {
  if (v != std::floor(v) || std::abs(v) > 1e9) in.Fail(what, "must be an integer");
  return static_cast<int>(v);
}

// A photo-block line "N v1 v2 ...": checks N and returns v.
std::vector<double> PhotoLine(LineReader& in,
                              int number,
                              const std::string& what,
                              size_t count,
                              std::vector<int>* decimals = nullptr) {
  const std::string& line = in.Next(what);
  std::vector<double> v = Numbers(in, line, what, count + 1, 0, decimals);
  if (AsInt(in, v[0], what + " photo number") != number) {
    in.Fail(what, "photo number " + std::to_string(static_cast<long>(v[0])) + " where " +
                      std::to_string(number) + " was expected");
  }
  if (decimals) decimals->erase(decimals->begin());
  return std::vector<double>(v.begin() + 1, v.end());
}

void ReadPoints(LineReader& in, const std::string& what, std::vector<PmPoint>* points) {
  while (!in.PeekBlank()) {
    const std::string& line = in.Next(what);
    const std::vector<double> v = Numbers(in, line, what, 7);
    PmPoint p;
    p.id = AsInt(in, v[0], what + " id");
    p.xyz = {v[1], v[2], v[3]};
    p.sigma = {v[4], v[5], v[6]};
    p.line = in.line();
    points->push_back(p);
  }
}

std::string Stem(const std::string& path) {
  std::string name = path;
  const size_t slash = name.find_last_of("/\\");
  if (slash != std::string::npos) name = name.substr(slash + 1);
  const size_t dot = name.rfind('.');
  if (dot != std::string::npos && dot > 0) name = name.substr(0, dot);
  return name;
}

// The per-photo camera lines are printed with fewer digits than the default camera (line 4).
// A photo whose every value equals the default camera's to the photo line's printed precision is
// taken to use that camera, with its full digits.
PmCamera BestCamera(const PhotoModelerExport& pm, size_t photo) {
  const PmCamera& inner = pm.photos[photo].inner;
  const std::vector<int>& dec = pm.photo_inner_decimals[photo];
  for (int k = 0; k < kPmCameraSize; ++k) {
    const double half_unit = 0.5 * std::pow(10.0, -dec[k]) * (1 + 1e-9);
    if (std::abs(inner[k] - pm.default_camera[k]) > half_unit) return inner;
  }
  return pm.default_camera;
}

// The field of a report photo that a parameter block ("Omega" ... "Zc") fills.
double* ReportField(PmReportPhoto* p, const std::string& parameter, bool sigma) {
  if (parameter == "Omega") return sigma ? &p->sigma_omega_deg : &p->omega_deg;
  if (parameter == "Phi") return sigma ? &p->sigma_phi_deg : &p->phi_deg;
  if (parameter == "Kappa") return sigma ? &p->sigma_kappa_deg : &p->kappa_deg;
  if (parameter == "Xc") return sigma ? &p->sigma_x : &p->x;
  if (parameter == "Yc") return sigma ? &p->sigma_y : &p->y;
  return sigma ? &p->sigma_z : &p->z;
}

}  // namespace

PhotoModelerExport ReadPhotoModelerExport(const std::string& path) {
  LineReader in(path);
  PhotoModelerExport pm;
  pm.path = path;
  pm.title = in.Next("title");
  {
    const std::vector<double> v = Numbers(in, in.Next("tolerance line"), "tolerance line", 2, 4);
    pm.tolerance = v[0];
    pm.max_iterations = AsInt(in, v[1], "maximum iterations");
    if (v.size() == 4) {
      pm.image_size.cols = AsInt(in, v[2], "image width");
      pm.image_size.rows = AsInt(in, v[3], "image height");
      if (pm.image_size.cols <= 0 || pm.image_size.rows <= 0) {
        in.Fail("image size", "image width and height must be positive");
      }
    }
  }
  {
    const std::vector<double> v =
        Numbers(in, in.Next("default standard deviations"), "default standard deviations", 9);
    std::copy(v.begin(), v.end(), pm.default_sigmas.begin());
  }
  {
    pm.default_camera_line = in.line() + 1;
    const std::vector<double> v = Numbers(in, in.Next("default camera"), "default camera",
                                          kPmCameraSize, 0, &pm.default_camera_decimals);
    std::copy(v.begin(), v.end(), pm.default_camera.begin());
    if (!(pm.default_camera[0] > 0.0)) in.Fail("default camera focal length", "must be > 0");
    const std::vector<double> s = Numbers(in, in.Next("default camera standard deviations"),
                                          "default camera standard deviations", kPmCameraSize);
    std::copy(s.begin(), s.end(), pm.default_camera_sigma.begin());
  }
  // Photo blocks of six lines: number and image path; X Y Z kappa phi omega; their sigmas; the
  // position covariances (may be blank); the camera; its sigmas. A blank line ends them.
  while (!in.PeekBlank()) {
    PmPhoto photo;
    const std::string& head = in.Next("photo");
    photo.line = in.line();
    std::istringstream hs(head);
    std::string number_token;
    hs >> number_token;
    int64_t number = 0;
    if (!ParseInt64(number_token, &number)) {
      in.Fail("photo number", "'" + number_token + "' is not a photo number");
    }
    photo.number = static_cast<int>(number);
    if (photo.number != static_cast<int>(pm.photos.size())) {
      in.Fail("photo number", "photo " + number_token + " where " +
                                  std::to_string(pm.photos.size()) + " was expected");
    }
    std::getline(hs >> std::ws, photo.image_path);
    while (!photo.image_path.empty() && std::isspace(static_cast<unsigned char>(photo.image_path.back()))) {
      photo.image_path.pop_back();
    }
    if (photo.image_path.empty()) in.Fail("image path", "the photo line has no image path");
    const std::string tag = "photo " + number_token + " ";
    std::vector<double> v = PhotoLine(in, photo.number, tag + "exterior orientation", 6);
    std::copy(v.begin(), v.end(), photo.outer.begin());
    v = PhotoLine(in, photo.number, tag + "exterior orientation sigmas", 6);
    std::copy(v.begin(), v.end(), photo.outer_sigma.begin());
    {
      const std::string& cov = in.Next(tag + "position covariances");
      if (!LineReader::IsBlank(cov)) Numbers(in, cov, tag + "position covariances", 4);
    }
    std::vector<int> decimals;
    v = PhotoLine(in, photo.number, tag + "camera", kPmCameraSize, &decimals);
    std::copy(v.begin(), v.end(), photo.inner.begin());
    if (!(photo.inner[0] > 0.0)) in.Fail(tag + "camera focal length", "must be > 0");
    v = PhotoLine(in, photo.number, tag + "camera sigmas", kPmCameraSize);
    std::copy(v.begin(), v.end(), photo.inner_sigma.begin());
    pm.photos.push_back(photo);
    pm.photo_inner_decimals.push_back(decimals);
  }
  if (pm.photos.empty()) in.Fail("photos", "the export has no photo");
  in.Next("blank line after the photos");
  ReadPoints(in, "control point", &pm.control);
  in.Next("blank line after the control points");
  ReadPoints(in, "object point", &pm.object);
  in.Next("blank line after the object points");
  std::set<int> known_points;
  for (const PmPoint& p : pm.object) known_points.insert(p.id);
  for (const PmPoint& p : pm.control) known_points.insert(p.id);
  std::set<std::pair<int, int>> seen;
  while (!in.PeekBlank()) {
    const std::string& line = in.Next("marked point");
    const std::vector<double> v = Numbers(in, line, "marked point", 6);
    PmMark m;
    m.photo = AsInt(in, v[0], "marked point photo");
    m.point = AsInt(in, v[1], "marked point id");
    m.x_px = v[2];
    m.y_px = v[3];
    m.sx_px = v[4];
    m.sy_px = v[5];
    m.line = in.line();
    if (m.photo < 0 || m.photo >= static_cast<int>(pm.photos.size())) {
      in.Fail("marked point photo", "photo " + std::to_string(m.photo) + " does not exist");
    }
    if (!known_points.count(m.point)) {
      in.Fail("marked point id", "point " + std::to_string(m.point) +
                                     " is neither a control nor an object point");
    }
    if (!(m.sx_px > 0.0) || !(m.sy_px > 0.0)) {
      in.Fail("marked point precision", "sx and sy must be > 0");
    }
    if (!seen.insert({m.photo, m.point}).second) {
      in.Fail("marked point", "point " + std::to_string(m.point) + " marked twice on photo " +
                                  std::to_string(m.photo));
    }
    pm.marks.push_back(m);
  }
  if (pm.marks.empty()) in.Fail("marked point", "the export has no marked point");
  return pm;
}

Iop IopFromPhotoModeler(const PmCamera& inner,
                        const ImageSize& image_size,
                        double* pixel_size_mm,
                        const std::string& where) {
  if (image_size.cols <= 0 || image_size.rows <= 0) {
    throw InputError(where, 2, "image size",
                     "the export does not give the image size in pixels (line 2), so pixel "
                     "coordinates cannot be converted");
  }
  const double ps_x = inner[3] / image_size.cols;
  const double ps_y = inner[4] / image_size.rows;
  if (!(ps_x > 0.0) || std::abs(ps_x - ps_y) > 1e-6 * ps_x) {
    std::ostringstream msg;
    msg << "format " << inner[3] << " x " << inner[4] << " mm over " << image_size.cols << " x "
        << image_size.rows << " px gives non-square pixels (" << ps_x << " x " << ps_y
        << " mm), which the camera model does not have";
    throw InputError(where, 0, "format size", msg.str());
  }
  *pixel_size_mm = ps_x;
  Iop iop;
  iop[kIopF] = inner[0];
  iop[kIopXo] = inner[1] - 0.5 * image_size.cols * ps_x;  // xp from the left edge
  iop[kIopYo] = 0.5 * image_size.rows * ps_x - inner[2];  // yp from the top edge, y down
  iop[kIopK1] = inner[5];
  iop[kIopK2] = inner[6];
  iop[kIopK3] = inner[7];
  iop[kIopP1] = inner[8];
  iop[kIopP2] = inner[9];
  iop[kIopP3] = 0.0;
  return iop;
}

Eop EopFromPhotoModeler(const std::array<double, 6>& outer) {
  Eop eop;
  eop[kEopKappa] = outer[3] * kDegToRad;
  eop[kEopPhi] = outer[4] * kDegToRad;
  eop[kEopOmega] = outer[5] * kDegToRad;
  eop[kEopXL] = outer[0];
  eop[kEopYL] = outer[1];
  eop[kEopZL] = outer[2];
  return eop;
}

void EopToPhotoModelerDegrees(const Eop& eop, double* omega_deg, double* phi_deg, double* kappa_deg) {
  *omega_deg = eop.omega() / kDegToRad;
  *phi_deg = eop.phi() / kDegToRad;
  *kappa_deg = eop.kappa() / kDegToRad;
}

std::vector<ControlPoint> ReadPhotoModelerControlFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "", "cannot open the file for reading");
  std::vector<ControlPoint> points;
  std::set<std::string> names;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::vector<std::string> f = SplitCsvLine(line);
    if (f.size() != 5 && f.size() != 8) {
      throw InputError(path, line_number, "",
                       "expected id, name, X, Y, Z[, sX, sY, sZ], found " +
                           std::to_string(f.size()) + " fields");
    }
    static const char* kFields[8] = {"id", "name", "X", "Y", "Z", "sX", "sY", "sZ"};
    int64_t id = 0;
    if (!ParseInt64(f[0], &id)) throw InputError(path, line_number, "id", "'" + f[0] + "' is not an id");
    double v[8] = {};
    for (size_t k = 2; k < f.size(); ++k) {
      if (!ParseFiniteDouble(f[k], &v[k])) {
        throw InputError(path, line_number, kFields[k], "'" + f[k] + "' is not a finite number");
      }
    }
    ControlPoint p;
    p.name = f[0];
    p.xyz = {v[2], v[3], v[4]};
    if (f.size() == 8) {
      const Eigen::Vector3d s(v[5], v[6], v[7]);
      if (!(s.minCoeff() > 0.0)) throw InputError(path, line_number, "sX", "sigmas must be > 0");
      p.sigma_m = s;
    }
    p.line = line_number;
    if (!names.insert(p.name).second) {
      throw InputError(path, line_number, "id", "control point " + p.name + " repeated");
    }
    points.push_back(p);
  }
  if (points.empty()) throw InputError(path, line_number, "", "no control point in the file");
  return points;
}

PhotoModelerImport ConvertPhotoModelerExport(const PhotoModelerExport& pm,
                                             const PhotoModelerImportOptions& options) {
  PhotoModelerImport out;
  std::set<std::string> names;
  for (size_t i = 0; i < pm.photos.size(); ++i) {
    const PmPhoto& photo = pm.photos[i];
    double ps = 0.0;
    const Iop iop = IopFromPhotoModeler(BestCamera(pm, i), pm.image_size, &ps, pm.path);
    const std::string name = Stem(photo.image_path);
    if (!names.insert(name).second) {
      throw InputError(pm.path, photo.line, "image path",
                       "two photos named " + name + " (camera names must be unique)");
    }
    out.rig.cameras.emplace_back(name, iop, EopFromPhotoModeler(photo.outer), pm.image_size, ps);
  }
  for (const PmMark& m : pm.marks) {
    const Camera& camera = out.rig.cameras[m.photo];
    if (std::abs(m.sx_px - m.sy_px) > 1e-12 * m.sx_px) {
      throw InputError(pm.path, m.line, "marked point precision",
                       "sx and sy differ; the observation files carry one sigma per point");
    }
    Observation o;
    o.camera = m.photo;
    o.point = std::to_string(m.point);
    o.measured = camera.PixelToPhoto({m.x_px, m.y_px});
    o.sigma_mm = m.sx_px * camera.pixel_size_mm();
    o.line = m.line;
    out.observations.push_back(o);
  }
  std::set<int> control_ids;
  for (const PmPoint& p : pm.control) control_ids.insert(p.id);
  for (const PmPoint& p : pm.object) {
    if (control_ids.count(p.id)) continue;
    ControlPoint op;
    op.name = std::to_string(p.id);
    op.xyz = p.xyz;
    op.line = p.line;
    out.object_points.push_back(op);
  }
  if (options.control_path.empty()) {
    for (const PmPoint& p : pm.control) {
      ControlPoint c;
      c.name = std::to_string(p.id);
      c.xyz = p.xyz;
      if (p.sigma.minCoeff() > 0.0) {
        c.sigma_m = p.sigma;
      } else if (p.sigma.maxCoeff() > 0.0) {
        throw InputError(pm.path, p.line, "control point sigma",
                         "some sigmas of control point " + c.name +
                             " are positive and some not (fixed or weighted?)");
      }
      c.line = p.line;
      out.control.push_back(c);
    }
    return out;
  }
  // A priori control from a file, moved into the export's frame by the mean offset (DBAT's way).
  std::vector<ControlPoint> file = ReadPhotoModelerControlFile(options.control_path);
  std::map<std::string, int> index = IndexByName(file);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), lo, hi;
  double max_sigma = 0.0;
  int n = 0;
  for (const PmPoint& p : pm.control) {
    const auto it = index.find(std::to_string(p.id));
    if (it == index.end()) {
      throw InputError(options.control_path, 0, "id",
                       "control point " + std::to_string(p.id) + " of the export (line " +
                           std::to_string(p.line) + ") is not in the control file");
    }
    const ControlPoint& c = file[it->second];
    const Eigen::Vector3d d = p.xyz - c.xyz;
    lo = n ? lo.cwiseMin(d) : d;
    hi = n ? hi.cwiseMax(d) : d;
    sum += d;
    ++n;
    if (c.sigma_m) max_sigma = std::max(max_sigma, c.sigma_m->maxCoeff());
    if (p.sigma.maxCoeff() > 0.0) max_sigma = std::max(max_sigma, p.sigma.maxCoeff());
  }
  if (n == 0) throw InputError(pm.path, 0, "control point", "the export has no control point");
  out.control_offset_m = sum / n;
  const double spread = (hi - lo).maxCoeff();
  if (spread > options.max_offset_spread_m + 4.0 * max_sigma) {
    std::ostringstream msg;
    msg << "the control file and the export disagree by more than a translation: the offsets "
           "spread over "
        << spread << " m";
    throw InputError(options.control_path, 0, "", msg.str());
  }
  for (const PmPoint& p : pm.control) {
    ControlPoint c = file[index.at(std::to_string(p.id))];
    c.xyz += out.control_offset_m;
    out.control.push_back(c);
  }
  return out;
}

void WritePhotoModelerImport(const PhotoModelerImport& import, const std::string& output_dir) {
  std::error_code ec;
  std::filesystem::create_directories(output_dir, ec);
  if (ec) throw InputError(output_dir, 0, "--output_dir", "cannot create the folder: " + ec.message());
  // Everything is converted before anything is written; each file is written atomically.
  WriteRig(output_dir + "/rig.yaml", import.rig);
  WriteObservations(output_dir + "/observations.csv", import.rig, import.observations);
  WriteControlPoints(output_dir + "/control.csv", import.control);
}

PmReport ReadPhotoModelerReport(const std::string& path) {
  LineReader in(path);
  PmReport report;
  PmReportPhoto* photo = nullptr;
  std::string parameter;  // Omega, Phi, Kappa, Xc, Yc, Zc of the current photo
  auto number_after = [&in](const std::string& line, const std::string& key) {
    const size_t at = line.find(key);
    std::istringstream rest(line.substr(at + key.size()));
    std::string token;
    rest >> token;
    double v = 0.0;
    if (!ParseFiniteDouble(token, &v)) in.Fail(key, "'" + token + "' is not a number");
    return v;
  };
  bool have_last_error = false;
  while (!in.AtEnd()) {
    const std::string& line = in.Next("report line");
    const std::vector<std::string> t = Tokens(line);
    if (t.empty()) continue;
    if (line.find("Last Error:") != std::string::npos) {
      report.last_error = number_after(line, "Last Error:");
      have_last_error = true;
    } else if (line.find("Overall RMS:") != std::string::npos &&
               line.find("pixels") != std::string::npos) {
      report.overall_rms_px = number_after(line, "Overall RMS:");
    } else if (t.size() == 3 && t[0] == "Photo" && t[1].back() == ':') {
      report.photos.emplace_back();
      photo = &report.photos.back();
      photo->number = std::atoi(t[1].c_str());
      photo->name = Stem(t[2]);
      parameter.clear();
    } else if (photo != nullptr && t.size() == 1 &&
               (t[0] == "Omega" || t[0] == "Phi" || t[0] == "Kappa" || t[0] == "Xc" ||
                t[0] == "Yc" || t[0] == "Zc")) {
      parameter = t[0];
    } else if (photo != nullptr && !parameter.empty() && t[0] == "Value:") {
      *ReportField(photo, parameter, /*sigma=*/false) = number_after(line, "Value:");
    } else if (photo != nullptr && !parameter.empty() && t[0] == "Deviation:" && t.size() >= 3) {
      *ReportField(photo, parameter, /*sigma=*/true) = number_after(line, t[1]);
      if (parameter == "Zc") parameter.clear();
    } else if (t[0] == "Quality" || (t.size() >= 2 && t[0] == "Point" && t[1] == "Marking")) {
      photo = nullptr;
      parameter.clear();
    }
  }
  if (!have_last_error) throw InputError(path, 0, "Last Error", "the report has no Last Error");
  if (report.photos.empty()) throw InputError(path, 0, "Photo", "the report lists no photo");
  return report;
}

}  // namespace collinear
