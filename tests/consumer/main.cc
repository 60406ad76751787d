// Reads a rig through the installed library and projects a point: proves the exported targets,
// headers and dependencies are complete.
#include <iostream>

#include "estimation/rig_io.h"
#include "frontend/frame.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const collinear::Rig rig = collinear::ReadRig(argv[1]);
  collinear::PixelPoint p;
  const auto status =
      rig.cameras.at(0).ProjectToPixel(Eigen::Vector3d(149.8, 246.7, 351.4), &p);
  std::cout << rig.cameras.size() << " " << collinear::ProjectionStatusName(status) << " "
            << collinear::PixelFormatName(collinear::PixelFormat::kMono8) << "\n";
  return 0;
}
