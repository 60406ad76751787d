// Entry points of the subcommands (one *_main.cc each). Flags are already parsed when they run.
#ifndef COLLINEAR_APPS_MAINS_H_
#define COLLINEAR_APPS_MAINS_H_

namespace collinear {
namespace apps {

int VersionMain();
int MotionSimMain();
int BalMain();
int ImportPhotoModelerMain();
int SurveyMain();
int TrackMain();
int RenderMain();
int VirtualRigMain();
int IntersectMain();
int ResectMain();
int DemoMain();
int LkMain();
int BenchMain();
int CalibrateMain();
int CompareTrackersMain();

}  // namespace apps
}  // namespace collinear

#endif  // COLLINEAR_APPS_MAINS_H_
