#include "frontend/camera_health.h"

#include <algorithm>
#include <cctype>
#include <sstream>

namespace collinear {
namespace {

// "frame 100.0 ms older" -> "frame # ms older": statuses of one kind share a key.
std::string ReasonKey(const std::string& status) {
  std::string out;
  for (size_t i = 0; i < status.size(); ++i) {
    const bool digit = std::isdigit(static_cast<unsigned char>(status[i])) != 0;
    const bool in_number = digit || (status[i] == '.' && !out.empty() && out.back() == '#' &&
                                     i + 1 < status.size() &&
                                     std::isdigit(static_cast<unsigned char>(status[i + 1])));
    if (!in_number) {
      out += status[i];
    } else if (out.empty() || out.back() != '#') {
      out += '#';
    }
  }
  return out;
}

}  // namespace

std::vector<CameraHealth> SummarizeCameraHealth(const std::vector<TrackRecord>& records) {
  std::vector<CameraHealth> out;
  if (records.empty()) return out;
  for (const CameraTrackState& c : records.front().cameras) {
    CameraHealth h;
    h.camera = c.camera;
    out.push_back(h);
  }
  std::vector<int> run(out.size(), 0);
  for (size_t i = 0; i < records.size(); ++i) {
    const TrackRecord& r = records[i];
    for (size_t k = 0; k < out.size() && k < r.cameras.size(); ++k) {
      const CameraTrackState& c = r.cameras[k];
      CameraHealth& h = out[k];
      ++h.sets;
      h.used += c.used;
      if (!c.status.empty()) {
        ++h.degraded;
        auto& reason = h.reasons[ReasonKey(c.status)];
        ++reason.first;
        reason.second = c.status;
        if (run[k]++ == 0) ++h.outages;
        h.longest_outage = std::max(h.longest_outage, run[k]);
      } else {
        if (run[k] > 0) h.last_outage_end = static_cast<int>(i);
        run[k] = 0;
      }
    }
  }
  for (size_t k = 0; k < out.size(); ++k) {
    if (run[k] > 0) {
      out[k].recovered = false;
      out[k].last_outage_end = -1;
    }
  }
  return out;
}

std::string FormatCameraHealth(const std::vector<CameraHealth>& health) {
  std::ostringstream out;
  out << "cameras:\n";
  for (const CameraHealth& h : health) {
    out << "  " << h.camera << ": in the fix in " << h.used << " of " << h.sets << " frame sets";
    if (h.degraded == 0) {
      out << ", never degraded\n";
      continue;
    }
    out << "; DEGRADED in " << h.degraded << " (" << h.outages
        << (h.outages == 1 ? " outage" : " outages") << ", longest " << h.longest_outage
        << " sets; "
        << (h.recovered ? "recovered by itself" : "still degraded at the end") << ")\n";
    std::vector<std::pair<int, std::string>> why;
    for (const auto& [key, v] : h.reasons) why.emplace_back(v.first, v.second);
    std::sort(why.rbegin(), why.rend());
    for (const auto& [n, example] : why) out << "    " << n << " x " << example << "\n";
  }
  return out.str();
}

}  // namespace collinear
