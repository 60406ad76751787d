#include "frontend/track_output.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "estimation/errors.h"

namespace collinear {

const char kTrackCsvHeader[] =
    "frame,t_ns,X,Y,Z,sX,sY,sZ,tip_X,tip_Y,tip_Z,n_cameras,latency_ms";
const char kTrackCsvSmootherColumns[] =
    ",smooth_X,smooth_Y,smooth_Z,smooth_sX,smooth_sY,smooth_sZ,smoother_ms";

namespace {
std::string Fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}
std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\t') {
      out += "\\t";
    } else if (u < 0x20) {
      // Other control characters (RFC 8259 forbids them raw), e.g. inside an OpenCV message.
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", u);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}
}  // namespace

std::string TrackCsvLine(const TrackRecord& r) {
  std::ostringstream out;
  out << r.frame << "," << r.t_ns << ",";
  if (r.has_fix) {
    out << Fmt(r.xyz.x(), 6) << "," << Fmt(r.xyz.y(), 6) << "," << Fmt(r.xyz.z(), 6) << ","
        << Fmt(std::sqrt(r.covariance(0, 0)), 6) << "," << Fmt(std::sqrt(r.covariance(1, 1)), 6)
        << "," << Fmt(std::sqrt(r.covariance(2, 2)), 6) << ",";
  } else {
    out << ",,,,,,";
  }
  if (r.has_fix && r.tip) {
    out << Fmt(r.tip->x(), 6) << "," << Fmt(r.tip->y(), 6) << "," << Fmt(r.tip->z(), 6) << ",";
  } else {
    out << ",,,";
  }
  out << r.n_cameras << "," << Fmt(r.latency_ms, 3);
  if (r.smoother_on) {
    const Eigen::Vector3d& x = r.smoothed_xyz;
    const Eigen::Matrix3d& c = r.smoothed_covariance;
    if (r.has_smoothed) {
      out << "," << Fmt(x.x(), 6) << "," << Fmt(x.y(), 6) << "," << Fmt(x.z(), 6) << ","
          << Fmt(std::sqrt(c(0, 0)), 6) << "," << Fmt(std::sqrt(c(1, 1)), 6) << ","
          << Fmt(std::sqrt(c(2, 2)), 6);
    } else {
      out << ",,,,,,";
    }
    out << "," << Fmt(r.smoother_ms, 3);
  }
  return out.str();
}

std::string TrackJsonLine(const TrackRecord& r) {
  std::ostringstream out;
  out << "{\"frame\":" << r.frame << ",\"t_ns\":" << r.t_ns << ",\"fix\":"
      << (r.has_fix ? "true" : "false");
  if (r.has_fix) {
    out << ",\"xyz\":[" << Fmt(r.xyz.x(), 6) << "," << Fmt(r.xyz.y(), 6) << ","
        << Fmt(r.xyz.z(), 6) << "],\"cov\":[";
    for (int i = 0; i < 9; ++i) out << (i ? "," : "") << r.covariance(i / 3, i % 3);
    out << "]";
    if (r.tip) {
      out << ",\"tip\":[" << Fmt(r.tip->x(), 6) << "," << Fmt(r.tip->y(), 6) << ","
          << Fmt(r.tip->z(), 6) << "]";
      if (r.tip_covariance) {
        out << ",\"tip_cov\":[";
        for (int i = 0; i < 9; ++i) out << (i ? "," : "") << (*r.tip_covariance)(i / 3, i % 3);
        out << "],\"tip_sigma\":[";
        for (int i = 0; i < 3; ++i) {
          out << (i ? "," : "") << Fmt(std::sqrt(std::max(0.0, (*r.tip_covariance)(i, i))), 6);
        }
        out << "]";
      }
    }
    out << ",\"sigma0_px\":" << Fmt(r.sigma0_px, 3);
    if (r.bwb_axis) {
      out << ",\"axis\":[" << Fmt(r.bwb_axis->x(), 6) << "," << Fmt(r.bwb_axis->y(), 6) << ","
          << Fmt(r.bwb_axis->z(), 6) << "]";
    }
  }
  if (!r.method.empty()) out << ",\"method\":" << JsonString(r.method);
  if (r.drill_measured > 0) {
    out << ",\"drill_measured\":" << r.drill_measured << ",\"drill_cameras\":" << r.drill_cameras;
    if (r.method == "drill" && std::isfinite(r.drill_sigma0)) out << ",\"drill_sigma0\":" << Fmt(r.drill_sigma0, 3);
  }
  out << ",\"geometry\":" << JsonString(r.geometry) << ",\"n_cameras\":" << r.n_cameras
      << ",\"latency_ms\":" << Fmt(r.latency_ms, 3);
  if (r.e2e_latency_ms >= 0.0) out << ",\"e2e_latency_ms\":" << Fmt(r.e2e_latency_ms, 3);
  if (r.smoother_on && r.has_smoothed) {
    out << ",\"smoothed_xyz\":[" << Fmt(r.smoothed_xyz.x(), 6) << ","
        << Fmt(r.smoothed_xyz.y(), 6) << "," << Fmt(r.smoothed_xyz.z(), 6)
        << "],\"smoothed_cov\":[";
    for (int i = 0; i < 9; ++i) out << (i ? "," : "") << r.smoothed_covariance(i / 3, i % 3);
    out << "]";
  }
  if (r.smoother_on) out << ",\"smoother_ms\":" << Fmt(r.smoother_ms, 3);
  out << ",\"cameras\":[";
  for (size_t i = 0; i < r.cameras.size(); ++i) {
    const CameraTrackState& c = r.cameras[i];
    out << (i ? "," : "") << "{\"camera\":" << JsonString(c.camera)
        << ",\"mode\":" << JsonString(c.mode) << ",\"class\":" << c.class_index
        << ",\"class_name\":" << JsonString(c.match_class) << ",\"score\":" << Fmt(c.score, 4)
        << ",\"residual_px\":" << Fmt(c.residual_px, 3) << ",\"used\":"
        << (c.used ? "true" : "false");
    if (c.c && c.r) out << ",\"c\":" << Fmt(*c.c, 3) << ",\"r\":" << Fmt(*c.r, 3);
    if (!c.status.empty()) out << ",\"status\":" << JsonString(c.status);
    if (!c.drill.empty()) out << ",\"drill\":" << JsonString(c.drill);
    out << "}";
  }
  out << "]}";
  return out.str();
}

TrackWriter::TrackWriter(const Options& options) : json_stdout_(options.json_stdout) {
  if (!options.csv_path.empty()) {
    csv_ = std::fopen(options.csv_path.c_str(), "w");
    if (csv_ == nullptr) throw InputError(options.csv_path, 0, "", "cannot write the track file");
    std::fprintf(csv_, "%s%s\n", kTrackCsvHeader,
                 options.smoother_columns ? kTrackCsvSmootherColumns : "");
    std::fflush(csv_);
  }
  if (!options.udp_destination.empty()) {
    const std::string& d = options.udp_destination;
    const size_t colon = d.rfind(':');
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    int port = colon == std::string::npos ? 0 : std::atoi(d.c_str() + colon + 1);
    if (colon == std::string::npos || port <= 0 || port > 65535 ||
        inet_pton(AF_INET, d.substr(0, colon).c_str(), &addr.sin_addr) != 1) {
      throw InputError("", 0, "udp", "expected an IPv4 host:port, got '" + d + "'");
    }
    addr.sin_port = htons(static_cast<uint16_t>(port));
    udp_fd_ = socket(AF_INET, SOCK_DGRAM, 0);
    if (udp_fd_ < 0) throw InputError("", 0, "udp", "cannot open a UDP socket");
    udp_addr_.resize(sizeof(addr));
    std::memcpy(udp_addr_.data(), &addr, sizeof(addr));
  }
}

TrackWriter::~TrackWriter() { Close(); }

void TrackWriter::Write(const TrackRecord& record) {
  if (csv_ != nullptr) {
    std::fprintf(csv_, "%s\n", TrackCsvLine(record).c_str());
    std::fflush(csv_);
  }
  if (json_stdout_ || udp_fd_ >= 0) {
    const std::string json = TrackJsonLine(record);
    if (json_stdout_) {
      std::fprintf(stdout, "%s\n", json.c_str());
      std::fflush(stdout);
    }
    if (udp_fd_ >= 0) {
      // Best effort: a datagram that cannot be sent (no listener) is not an error.
      sendto(udp_fd_, json.data(), json.size(), 0,
             reinterpret_cast<const sockaddr*>(udp_addr_.data()),
             static_cast<socklen_t>(udp_addr_.size()));
    }
  }
}

void TrackWriter::Close() {
  if (csv_ != nullptr) {
    std::fclose(csv_);
    csv_ = nullptr;
  }
  if (udp_fd_ >= 0) {
    close(udp_fd_);
    udp_fd_ = -1;
  }
}

}  // namespace collinear
