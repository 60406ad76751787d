#include "estimation/observations_io.h"

#include <cstdio>
#include <set>
#include <sstream>
#include <tuple>

#include "estimation/atomic_file.h"
#include "estimation/csv.h"
#include "estimation/errors.h"

namespace collinear {

std::vector<Observation> ReadObservations(const std::string& path,
                                          const Rig& rig,
                                          const ObservationReadOptions& options) {
  CsvReader csv(path);
  csv.RequireColumns({"camera", "point"});
  const bool pixels = csv.HasColumn("c") || csv.HasColumn("r");
  const bool photo = csv.HasColumn("x_mm") || csv.HasColumn("y_mm");
  if (pixels == photo) {
    throw InputError(path, 1, "", "the header needs either c,r (pixels) or x_mm,y_mm (mm)");
  }
  if (pixels) csv.RequireColumns({"c", "r"});
  if (photo) csv.RequireColumns({"x_mm", "y_mm"});
  if (csv.HasColumn("sigma_px") && csv.HasColumn("sigma_mm")) {
    throw InputError(path, 1, "sigma_mm", "give sigma_px or sigma_mm, not both");
  }
  const bool has_frame = csv.HasColumn("frame");
  std::vector<Observation> out;
  std::set<std::tuple<int64_t, int, std::string>> seen;
  while (csv.NextRow()) {
    Observation o;
    o.line = csv.line();
    const std::string& cam = csv.GetString("camera");
    o.camera = rig.FindCamera(cam);
    if (o.camera < 0) csv.Fail("camera", "unknown camera '" + cam + "' (not in the rig)");
    const Camera& camera = rig.cameras[o.camera];
    o.point = csv.GetString("point");
    if (has_frame) {
      o.frame = csv.GetInt("frame");
      if (o.frame < 0) csv.Fail("frame", "must be >= 0");
    }
    if (pixels) {
      if (!camera.has_image_geometry()) {
        csv.Fail("c", "camera " + cam + " has no image_size/pixel_size_mm in the rig, so pixel "
                      "coordinates cannot be converted");
      }
      const PixelPoint p{csv.GetDouble("c"), csv.GetDouble("r")};
      o.measured = camera.PixelToPhoto(p);
    } else {
      o.measured = {csv.GetDouble("x_mm"), csv.GetDouble("y_mm")};
    }
    if (csv.HasColumn("sigma_px")) {
      if (!camera.has_image_geometry()) {
        csv.Fail("sigma_px", "camera " + cam + " has no pixel size in the rig");
      }
      o.sigma_mm = csv.GetDouble("sigma_px") * camera.pixel_size_mm();
      if (!(o.sigma_mm > 0.0)) csv.Fail("sigma_px", "must be > 0");
    } else if (csv.HasColumn("sigma_mm")) {
      o.sigma_mm = csv.GetDouble("sigma_mm");
      if (!(o.sigma_mm > 0.0)) csv.Fail("sigma_mm", "must be > 0");
    } else if (camera.has_image_geometry()) {
      o.sigma_mm = options.default_sigma_px * camera.pixel_size_mm();
    } else if (options.default_sigma_mm > 0.0) {
      o.sigma_mm = options.default_sigma_mm;
    } else {
      csv.Fail("sigma_mm", "camera " + cam + " has no pixel size: give a sigma_mm column");
    }
    if (!seen.emplace(o.frame, o.camera, o.point).second) {
      csv.Fail("point", "point '" + o.point + "' observed twice by " + cam +
                            (has_frame ? " in frame " + std::to_string(o.frame) : ""));
    }
    out.push_back(o);
  }
  if (out.empty()) throw InputError(path, csv.line(), "", "no observations in the file");
  return out;
}

std::vector<ControlPoint> ReadControlPoints(const std::string& path) {
  CsvReader csv(path);
  csv.RequireColumns({"point", "X", "Y", "Z"});
  const int n_sigma = csv.HasColumn("sX") + csv.HasColumn("sY") + csv.HasColumn("sZ");
  if (n_sigma != 0 && n_sigma != 3) {
    throw InputError(path, 1, "sX", "give all of sX,sY,sZ or none");
  }
  std::vector<ControlPoint> out;
  std::set<std::string> names;
  while (csv.NextRow()) {
    ControlPoint p;
    p.line = csv.line();
    p.name = csv.GetString("point");
    if (!names.insert(p.name).second) csv.Fail("point", "point '" + p.name + "' appears twice");
    p.xyz = {csv.GetDouble("X"), csv.GetDouble("Y"), csv.GetDouble("Z")};
    if (n_sigma == 3) {
      const int empty = csv.IsEmpty("sX") + csv.IsEmpty("sY") + csv.IsEmpty("sZ");
      if (empty != 0 && empty != 3) csv.Fail("sX", "give all of sX,sY,sZ or none for a point");
      if (empty == 0) {
        const Eigen::Vector3d s(csv.GetDouble("sX"), csv.GetDouble("sY"), csv.GetDouble("sZ"));
        if (!(s.minCoeff() > 0.0)) csv.Fail("sX", "sigmas must be > 0 (leave empty for fixed)");
        p.sigma_m = s;
      }
    }
    out.push_back(p);
  }
  if (out.empty()) throw InputError(path, csv.line(), "", "no control points in the file");
  return out;
}

std::map<std::string, int> IndexByName(const std::vector<ControlPoint>& points) {
  std::map<std::string, int> index;
  for (size_t i = 0; i < points.size(); ++i) index[points[i].name] = static_cast<int>(i);
  return index;
}

namespace {
std::string Num(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
  return buf;
}
}  // namespace

void WriteObservations(const std::string& path,
                       const Rig& rig,
                       const std::vector<Observation>& observations) {
  bool pixels = true;
  bool frames = false;
  for (const Observation& o : observations) {
    pixels = pixels && rig.cameras.at(o.camera).has_image_geometry();
    frames = frames || o.frame >= 0;
  }
  AtomicFile file(path);
  std::ostream& out = file.stream();
  out << "camera,point," << (frames ? "frame," : "")
      << (pixels ? "c,r,sigma_px\n" : "x_mm,y_mm,sigma_mm\n");
  for (const Observation& o : observations) {
    const Camera& cam = rig.cameras.at(o.camera);
    out << cam.name() << "," << o.point << ",";
    if (frames) out << o.frame << ",";
    if (pixels) {
      const PixelPoint p = cam.PhotoToPixel(o.measured);
      out << Num(p.c, 12) << "," << Num(p.r, 12) << "," << Num(o.sigma_mm / cam.pixel_size_mm(), 8)
          << "\n";
    } else {
      out << Num(o.measured.x, 12) << "," << Num(o.measured.y, 12) << "," << Num(o.sigma_mm, 8)
          << "\n";
    }
  }
  file.Commit();
}

void WriteControlPoints(const std::string& path, const std::vector<ControlPoint>& points) {
  bool sigmas = false;
  for (const ControlPoint& p : points) sigmas = sigmas || p.sigma_m.has_value();
  AtomicFile file(path);
  std::ostream& out = file.stream();
  out << "point,X,Y,Z" << (sigmas ? ",sX,sY,sZ" : "") << "\n";
  for (const ControlPoint& p : points) {
    out << p.name << "," << Num(p.xyz.x(), 15) << "," << Num(p.xyz.y(), 15) << ","
        << Num(p.xyz.z(), 15);
    if (sigmas) {
      if (p.sigma_m) {
        out << "," << Num(p.sigma_m->x(), 8) << "," << Num(p.sigma_m->y(), 8) << ","
            << Num(p.sigma_m->z(), 8);
      } else {
        out << ",,,";
      }
    }
    out << "\n";
  }
  file.Commit();
}

}  // namespace collinear
