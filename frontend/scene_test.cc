// Scene files: the shipped scenes read and match the dissertation's setup; malformed scenes fail
// with file:line and the field.
#include "frontend/scene.h"

#include <fstream>

#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

TEST(SceneTest, RoomMatchesTheDissertation) {
  const Scene s = ReadScene(testing::ConfigPath("scenes/room.yaml"));
  EXPECT_EQ(s.control_targets.size(), 82u);  // section 3.1.2
  EXPECT_EQ(s.target, TargetKind::kDrill);
  EXPECT_EQ(s.mockup_positions.size(), 4u);
  ASSERT_TRUE(s.cone_target.has_value());
  const Rig rig = ReadRig(s.rig_path);
  ASSERT_EQ(rig.cameras.size(), 4u);
  const Eigen::Vector3d lo = s.room.origin - s.room.size, hi = s.room.origin + s.room.size;
  EXPECT_NEAR(hi.z() - lo.z(), 2.5, 1e-9);
  for (const Camera& c : rig.cameras) {
    // Every camera inside the room, in an upper corner (within 0.2 m of the ceiling, 0.25 m of an
    // end wall).
    const Eigen::Vector3d p = c.center();
    EXPECT_TRUE((p - lo).minCoeff() > 0 && (hi - p).minCoeff() > 0) << c.name();
    EXPECT_LT(hi.z() - p.z(), 0.2) << c.name();
    const double dx = std::min(p.x() - lo.x(), hi.x() - p.x());
    EXPECT_LT(dx, 0.25) << c.name();
  }
  // Targets on the walls and the floor, facing into the room, 1 mm off their surface.
  for (const ControlTarget& t : s.control_targets) {
    const Eigen::Vector3d off_lo = t.center - lo, off_hi = hi - t.center;
    const double gap = std::min(off_lo.minCoeff(), off_hi.minCoeff());
    EXPECT_NEAR(gap, 0.001, 1e-9) << t.name;
    EXPECT_NEAR(t.normal.norm(), 1.0, 1e-12);
    EXPECT_GT((s.room.origin - t.center).dot(t.normal), 0.0) << t.name;
  }
  // The drill: bit length from the BWB centre to the tip.
  TargetPose pose;
  pose.position = {150, 246, 351};
  pose.direction = Eigen::Vector3d(1, 1, 0).normalized();
  EXPECT_NEAR((TargetTip(s, pose) - pose.position).norm(), s.drill.bit_length_m, 1e-12);
  const auto shapes = TargetShapes(s, pose);
  ASSERT_FALSE(shapes.empty());
  EXPECT_EQ(shapes[0].name, "bwb");
  ASSERT_EQ(shapes[0].bands.size(), 3u);
  EXPECT_NEAR(shapes[0].bands[1].to_m - shapes[0].bands[1].from_m, s.drill.stripe_width_m, 1e-12);
  // The white stripe is centred on the BWB centre.
  const Eigen::Vector3d white_centre =
      shapes[0].origin + 0.5 * (shapes[0].bands[1].from_m + shapes[0].bands[1].to_m) *
                             shapes[0].frame.col(2);
  EXPECT_NEAR((white_centre - pose.position).norm(), 0.0, 1e-12);
}

TEST(SceneTest, ClutteredAndStereoScenesRead) {
  const Scene c = ReadScene(testing::ConfigPath("scenes/room_cluttered.yaml"));
  EXPECT_EQ(c.control_targets.size(), 82u);
  EXPECT_GE(c.occluders.size(), 2u);
  EXPECT_GE(c.light.changes.size(), 1u);
  EXPECT_LT(c.light.LevelAt(40.0), 0.9 * c.light.LevelAt(0.0));
  int striped = 0;
  for (const Shape& s : c.objects) striped += s.bands.size() == 3;
  EXPECT_GE(striped, 2);
  // Occluders move.
  EXPECT_GT((OccluderShapes(c, 0.0)[0].origin - OccluderShapes(c, 12.0)[0].origin).norm(), 1.0);
  const Scene st = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
  EXPECT_EQ(st.target, TargetKind::kBook);
  EXPECT_EQ(ReadRig(st.rig_path).cameras.size(), 2u);
}

TEST(SceneTest, LightRampsLinearly) {
  Light l;
  l.level = 1.0;
  l.changes = {{10.0, 0.5, 2.0}, {20.0, 2.0, 0.0}};
  EXPECT_DOUBLE_EQ(l.LevelAt(5.0), 1.0);
  EXPECT_DOUBLE_EQ(l.LevelAt(11.0), 0.75);
  EXPECT_DOUBLE_EQ(l.LevelAt(15.0), 0.5);
  EXPECT_DOUBLE_EQ(l.LevelAt(25.0), 2.0);
}

// Writes a scene file and expects ReadScene to fail naming the location.
void ExpectSceneError(const std::string& body, const std::string& where,
                      const std::string& what) {
  const std::string dir = testing::MakeTempDir("scene_test");
  const std::string path = dir + "/bad.yaml";
  std::ofstream(path) << body;
  try {
    ReadScene(path);
    FAIL() << "expected an error for:\n" << body;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path + ":" + where), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

const char* kRoom =
    "rig: ../room_rig.yaml\n"
    "room: {min: [0, 0, 0], max: [4, 4, 2.5], walls: {albedo: [0.5, 0.5, 0.5]}}\n";

TEST(SceneTest, MalformedScenesNameFileLineAndField) {
  ExpectSceneError(std::string(kRoom) + "objects:\n  - {type: box, center: [1, 1, 1]}\n",
                   "4: field 'objects[0].half_size'", "missing field");
  ExpectSceneError(std::string(kRoom) +
                       "objects:\n  - {type: sphere, center: [1, 1, 1], radius_m: big, "
                       "material: {albedo: [1, 1, 1]}}\n",
                   "4: field 'objects[0].radius_m'", "not a number");
  ExpectSceneError(std::string(kRoom) + "colour: red\n", "3: field 'colour'", "unknown key");
  ExpectSceneError(std::string(kRoom) +
                       "objects:\n  - {type: pyramid, material: {albedo: [1, 1, 1]}}\n",
                   "4: field 'objects[0].type'", "unknown shape type");
  ExpectSceneError("rig: x.yaml\nroom: {min: [0, 0, 0], max: [4, 4, -1], walls: {albedo: [0.5, "
                   "0.5, 0.5]}}\n",
                   "2: field 'room.max'", "must exceed room.min");
  ExpectSceneError(std::string(kRoom) +
                       "objects:\n  - {type: disc, center: [1, 1, 1], normal: [0, 0, 0], "
                       "radius_m: 0.1, material: {albedo: [1, 1, 1]}}\n",
                   "4: field 'objects[0].normal'", "zero vector");
  ExpectSceneError(std::string(kRoom) + "target: {type: drill, bit_length_m: -1}\n",
                   "3: field 'target.bit_length_m'", "must be positive");
  ExpectSceneError(std::string(kRoom) + "light: {level: 1, changes: [{t_s: 5, level: 0.5}, "
                                        "{t_s: 1, level: 1}]}\n",
                   "3: field 'light.changes[1].t_s'", "time order");
  ExpectSceneError(std::string(kRoom) + "objects: [\n", "", "malformed YAML");
  ExpectSceneError("room: {}\n", "1: field 'rig'", "missing field");
}

}  // namespace
}  // namespace collinear
