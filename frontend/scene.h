// The synthetic world (issue 4 §1): a scene of analytic shapes (boxes, cylinders, cones, spheres,
// discs, planar boards) in the survey frame of a rig, with the dissertation's target (the drill
// with black-white-black stripes around its chuck, Figure 3.7, or the stereo experiment's book
// marker, Figure 4.7), control targets, occluders that move, and a light level that changes.
//
// Scene files are YAML (configs/scenes/*.yaml); every error names file, line and field:
//
//   rig: ../room_rig.yaml            # relative to the scene file
//   frame_rate_hz: 10
//   light: {level: 1.0, ambient: 0.3, changes: [{t_s: 40, level: 0.55, ramp_s: 2}]}
//   room: {min: [X, Y, Z], max: [X, Y, Z], floor: MATERIAL, walls: MATERIAL, ceiling: MATERIAL}
//   volume: {min: [...], max: [...]}   # where the random walk may go (m)
//   control_targets: {radius_m: 0.025, ring_radius_m: 0.05,
//                     points: [{name: T01, X: .., Y: .., Z: .., normal: [nx, ny, nz]}, ...]}
//   objects: [SHAPE, ...]              # static
//   occluders: [{shape: SHAPE, offset: [dX, dY, dZ], period_s: 20, phase: 0}, ...]
//   target: {type: drill, bwb_radius_m, stripe_width_m, bit_length_m, ...} | {type: book, ...}
//   cone_target: {apex: [...], height_m: 0.12, radius_m: 0.05}
//   mockup_positions: [{position: [...], direction: [...], roll_deg: 0}, ...]
//
//   MATERIAL = {albedo: [r, g, b], texture: solid|noise, texture_scale_m: 0.1,
//               texture_contrast: 0.3}          # albedo: linear reflectance 0..1
//   SHAPE = {type: box, name, center: [...], half_size: [...], yaw_deg: 0, material: MATERIAL}
//         | {type: cylinder, name, base: [...], axis: [...], radius_m, length_m, material,
//            bands: [{from_m, to_m, material}]}      # bands measured from the base along axis
//         | {type: cone, name, apex: [...], axis: [...], height_m, radius_m, material}
//         | {type: sphere, name, center: [...], radius_m, material}
//         | {type: disc, name, center: [...], normal: [...], radius_m, material}
#ifndef COLLINEAR_FRONTEND_SCENE_H_
#define COLLINEAR_FRONTEND_SCENE_H_

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace collinear {

enum class TextureKind { kSolid, kNoise };

struct Material {
  Eigen::Vector3d albedo{0.5, 0.5, 0.5};  // linear RGB reflectance, 0..1
  TextureKind texture = TextureKind::kSolid;
  double texture_scale_m = 0.1;    // feature size of the procedural noise, m
  double texture_contrast = 0.0;   // relative modulation of the albedo by the noise, 0..1
};

enum class ShapeKind { kBox, kCylinder, kCone, kSphere, kDisc, kRect };
const char* ShapeKindName(ShapeKind kind);

// A band of a cylinder, [from_m, to_m] along its axis from the base.
struct Band {
  double from_m = 0.0;
  double to_m = 0.0;
  Material material;
};

// A ring of a disc, from the previous ring's outer radius (0 for the first) to outer_radius_m.
struct Ring {
  double outer_radius_m = 0.0;
  Material material;
};

// Patterns painted on discs and rects. Pattern edges are region boundaries, which the renderer
// anti-aliases.
enum class SurfacePattern {
  kPlain,        // one material (rings for discs)
  kQuadrants,    // disc: four quadrants alternating material / rings[0] material (a marker)
  kChessboard,   // rect: board_cols x board_rows squares of square_m, black first, white margin
  kCircles,      // rect: a symmetric grid of black circles (diameter 0.5 square_m) on white
};

// One analytic shape with exact ray intersection. The local frame's columns are the local x, y,
// z axes in the world; z is the axis of cylinders and cones and the normal of discs and rects.
struct Shape {
  ShapeKind kind = ShapeKind::kBox;
  std::string name;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // box, sphere, disc, rect: centre;
                                                     // cylinder: base centre; cone: apex (m)
  Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();
  // box: half extents; cylinder: (radius, -, length); cone: (base radius, -, height);
  // sphere: (radius, -, -); disc: (radius, -, -); rect: (half width, half height, -). m.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Material material;
  std::vector<Band> bands;          // cylinder: painted bands (else material)
  std::vector<Ring> rings;          // disc: painted rings (else material)
  std::vector<Material> faces;      // box: materials of the faces -x, +x, -y, +y, -z, +z (or none)
  bool inside = false;              // box seen from inside (the room)
  SurfacePattern pattern = SurfacePattern::kPlain;
  int board_cols = 0;               // rect pattern: squares across (local x)
  int board_rows = 0;               // rect pattern: squares down (local y)
  double square_m = 0.0;            // rect pattern: square size, m
};

// The pose of the tracked target. Drill: position = BWB centre, direction = unit bit direction
// (chuck -> tip), roll about it. Book: position = marker centre, direction = cover normal.
struct TargetPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // m
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  // unit
  double roll_rad = 0.0;
};

struct LightChange {
  double t_s = 0.0;     // start of the change, s
  double level = 1.0;   // level after it
  double ramp_s = 0.0;  // duration of the linear ramp, s
};

struct Light {
  double level = 1.0;    // global illumination level at t = 0 (1 = nominal)
  double ambient = 0.3;  // share of the shading that does not depend on the surface angle
  std::vector<LightChange> changes;  // in time order
  // The level at scene time t_s.
  double LevelAt(double t_s) const;
};

struct ControlTarget {
  std::string name;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // surveyed position, m
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, facing into the room
};

// A shape moving back and forth: origin(t) = origin + s(t) offset, s = (1 - cos(2 pi (t /
// period + phase))) / 2.
struct Occluder {
  Shape shape;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // m
  double period_s = 20.0;
  double phase = 0.0;  // fraction of a period
};

enum class TargetKind { kNone, kDrill, kBook };
const char* TargetKindName(TargetKind kind);

// The construction drill of Figure 3.7, in its own frame (z along the bit, from the BWB centre).
struct DrillParams {
  double bwb_radius_m = 0.025;      // radius of the striped chuck
  double stripe_width_m = 0.02;     // width of each of the three stripes (B, W, B)
  double bit_length_m = 0.30;       // BWB centre to bit tip (the sphere radius of Figure 3.20)
  double bit_radius_m = 0.008;      // half the bit thickness
  double nose_length_m = 0.03;      // chuck nose between the stripes and the bit
  double body_radius_m = 0.045;     // motor housing behind the chuck
  double body_length_m = 0.22;
  double handle_length_m = 0.16;    // pistol grip below the body
  Eigen::Vector3d body_color{0.85, 0.62, 0.06};  // linear RGB: the drill is yellow
  Eigen::Vector3d black{0.04, 0.04, 0.04};       // the stripes' black
  Eigen::Vector3d white{0.92, 0.92, 0.92};       // the stripes' white
};

// The book with a marker of Figure 4.7 (chapter 4's stereo experiment).
struct BookParams {
  Eigen::Vector3d size_m{0.17, 0.24, 0.035};  // cover width, height, thickness
  double marker_radius_m = 0.03;              // quadrant marker on the cover
  Material cover{Eigen::Vector3d(0.55, 0.15, 0.12), TextureKind::kNoise, 0.01, 0.6};
};

struct ConeTarget {
  Eigen::Vector3d apex = Eigen::Vector3d::Zero();  // the surveyed point the tip touches, m
  double height_m = 0.12;
  double radius_m = 0.05;
};

struct Scene {
  std::string path;       // the scene file
  std::string rig_path;   // resolved rig path
  double frame_rate_hz = 10.0;
  Light light;
  Shape room;             // an inside box
  Eigen::Vector3d volume_min = Eigen::Vector3d::Zero();  // tracking volume (m); empty = room
  Eigen::Vector3d volume_max = Eigen::Vector3d::Zero();
  double target_radius_m = 0.025;       // white disc of a control target
  double target_ring_radius_m = 0.05;   // black surround
  std::vector<ControlTarget> control_targets;
  std::vector<Shape> objects;
  std::vector<Occluder> occluders;
  TargetKind target = TargetKind::kNone;
  DrillParams drill;
  BookParams book;
  std::optional<ConeTarget> cone_target;
  std::vector<TargetPose> mockup_positions;
};

// Reads and validates a scene file. Throws InputError (file, line, field) for malformed YAML, a
// missing, unknown or non-numeric field, a non-positive size, a zero axis, a bad texture name.
Scene ReadScene(const std::string& path);

// Shapes that never move: the control targets (discs just off their surface), the objects and
// the cone target (not the room box).
std::vector<Shape> StaticShapes(const Scene& scene);
// The target's shapes at a pose. shapes->at(i).name tells the part: "bwb" is the striped chuck
// (bands 0 black, 1 white, 2 black), "marker" the book's marker.
std::vector<Shape> TargetShapes(const Scene& scene, const TargetPose& pose);
// The occluders at scene time t_s.
std::vector<Shape> OccluderShapes(const Scene& scene, double t_s);
// Point of interest of the target at a pose: the drill-bit tip (position + bit length *
// direction), or the marker centre for the book.
Eigen::Vector3d TargetTip(const Scene& scene, const TargetPose& pose);
// The local frame of a target pose: z = direction, x = "up" (world Z projected, rotated by roll).
Eigen::Matrix3d TargetFrame(const TargetPose& pose);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_SCENE_H_
