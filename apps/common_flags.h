// Flags shared by several subcommands, defined once here (a subcommand lists the ones it reads in
// apps/subcommands.cc), and the small helpers that turn them into library options. The libraries
// never read flags: every *_main.cc goes through these OptionsFromFlags-style functions.
#ifndef COLLINEAR_APPS_COMMON_FLAGS_H_
#define COLLINEAR_APPS_COMMON_FLAGS_H_

#include <gflags/gflags.h>

#include <cstdint>
#include <string>
#include <vector>

#include "estimation/camera.h"
#include "estimation/intersection.h"
#include "estimation/network.h"
#include "estimation/observations_io.h"
#include "estimation/resection.h"

DECLARE_string(rig);           // rig YAML
DECLARE_string(observations);  // observation CSV
DECLARE_string(control);       // control-point CSV
DECLARE_string(output);        // the job's output file
DECLARE_string(output_dir);    // the job's output folder
DECLARE_string(camera);        // a camera name of the rig
DECLARE_string(solver);        // less (ceres later)
DECLARE_double(sigma_px);      // a priori / simulated sigma of an image coordinate, pixels
DECLARE_string(weight_model);  // propagated | isotropic
DECLARE_bool(quiet);           // no progress or summary on stdout
DECLARE_int32(seed);           // seed of every random choice
DECLARE_int64(frames);         // frames / frame sets, 0: the job's default
DECLARE_string(report);        // text report file
DECLARE_string(plot);          // plot PNG

namespace collinear {
namespace apps {

// The value of a string flag that the job cannot run without; throws InputError
// "flag --NAME is required" when it is empty.
std::string RequiredFlag(const char* name, const std::string& value);

// The estimators a job can use; only LESS exists so far (Ceres comes with the problem builder).
enum class Solver { kLess };
const char* SolverName(Solver solver);
// Throws InputError naming the flag for an unknown or unavailable solver.
Solver SolverFromName(const std::string& name);

// --sigma_px -> the default sigma of observation files without a sigma column; throws InputError
// for a non-positive or non-finite value.
ObservationReadOptions ObservationOptionsFromFlags();
// --weight_model -> WeightModel (InputError for an unknown name).
WeightModel WeightModelFromFlags();
IntersectionOptions IntersectionOptionsFromFlags();
ResectionOptions ResectionOptionsFromFlags();

// The observations of one point in one frame (one intersection).
struct ObservationGroup {
  int64_t frame = -1;  // -1 when the file has no frame column
  std::string point;
  std::vector<int> indices;  // into the observation list, in file order
};

// Groups observations by (frame, point): frames ascending, points within a frame in the order of
// their first observation.
std::vector<ObservationGroup> GroupByFramePoint(const std::vector<Observation>& observations);

// Every group must hold observations from at least two cameras (a point seen by one camera
// cannot be intersected); throws InputError naming the file, the line of the lonely observation,
// the field `point`, the camera and the frame.
void CheckPartners(const std::vector<ObservationGroup>& groups,
                   const std::vector<Observation>& observations,
                   const Rig& rig,
                   const std::string& path);

// The intersection input of one group.
std::vector<IntersectionObservation> IntersectionInput(
    const ObservationGroup& group, const std::vector<Observation>& observations);

// Intersects every group with the observations' cameras of rig, all before anything is written.
// A degenerate point is a GeometryError naming the file, the line of its first observation, the
// point and the frame.
std::vector<IntersectionResult> IntersectGroups(const Rig& rig,
                                                const std::vector<Observation>& observations,
                                                const std::vector<ObservationGroup>& groups,
                                                const IntersectionOptions& options,
                                                const std::string& path);

// Writes the intersect output atomically: header frame,point,X,Y,Z,sX,sY,sZ,sigma0,n_cameras;
// X, Y, Z and sigmas in m (sigmas with the a priori sigma0 = 1), sigma0 estimated; frame empty
// when the observations have no frame; sigma0 empty when not estimable.
void WriteIntersectedPoints(const std::string& path,
                            const std::vector<ObservationGroup>& groups,
                            const std::vector<IntersectionResult>& results);

// A file of configs/ (e.g. room_rig.yaml): ./configs, then the source tree above the executable
// (<src>/build/bin/collinear), then the installed share/collinear/configs. InputError when none
// has it.
std::string FindConfig(const std::string& name);

}  // namespace apps
}  // namespace collinear

#endif  // COLLINEAR_APPS_COMMON_FLAGS_H_
