// Renderer (see renderer.hpp).
#include "lsre/sim/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace lsre::sim {
namespace {

constexpr int kSupersample = 2;
constexpr double kNearPlane = 0.3;
constexpr double kDrawBehind = 70.0;  // metres of road drawn behind and ahead of the ego
constexpr double kDrawAhead = 160.0;

struct Vector3 {
  double x, y, z;  // world: x, y on the ground, z up
};

/// A camera's view: position, axes, intrinsics at the supersampled size.
struct View {
  Vector3 position;
  double cos_yaw, sin_yaw;
  double focal, centre_x, centre_y;
};

struct LightModel {
  double daylight;  // scales lit surfaces
  Colour sky_top, sky_horizon, ground, fog;
};

LightModel light_model(const Lighting& lighting) {
  switch (lighting.time_of_day) {
    case TimeOfDay::day:
      return {1.0, {0.45, 0.65, 0.95}, {0.8, 0.87, 0.95}, {0.32, 0.42, 0.25}, {0.78, 0.8, 0.82}};
    case TimeOfDay::dusk:
      return {0.6, {0.25, 0.25, 0.45}, {0.95, 0.55, 0.3}, {0.22, 0.25, 0.18}, {0.6, 0.5, 0.45}};
    case TimeOfDay::night:
      return {0.22, {0.02, 0.02, 0.05}, {0.08, 0.08, 0.12}, {0.05, 0.06, 0.05}, {0.1, 0.1, 0.12}};
  }
  return {};
}

cv::Scalar to_bgr(const Colour& colour) {
  return {std::clamp(colour.b, 0.0, 1.0) * 255.0, std::clamp(colour.g, 0.0, 1.0) * 255.0,
          std::clamp(colour.r, 0.0, 1.0) * 255.0};
}

Colour mix(const Colour& a, const Colour& b, double t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
}

Colour scale(const Colour& colour, double factor) { return {colour.r * factor, colour.g * factor, colour.b * factor}; }

/// World point in the camera frame: x right, y down, z forward.
Vector3 to_camera(const View& view, const Vector3& point) {
  const double dx = point.x - view.position.x;
  const double dy = point.y - view.position.y;
  const double forward = dx * view.cos_yaw + dy * view.sin_yaw;
  const double left = -dx * view.sin_yaw + dy * view.cos_yaw;
  return {-left, view.position.z - point.z, forward};
}

/// Draws a convex world polygon: clipped at the near plane, projected, filled.
void fill_polygon(cv::Mat& canvas, const View& view, const std::vector<Vector3>& world_points, const cv::Scalar& bgr) {
  std::vector<Vector3> camera;
  camera.reserve(world_points.size());
  for (const Vector3& point : world_points) camera.push_back(to_camera(view, point));
  std::vector<Vector3> clipped;
  for (std::size_t i = 0; i < camera.size(); ++i) {  // Sutherland-Hodgman against z = near
    const Vector3& a = camera[i];
    const Vector3& b = camera[(i + 1) % camera.size()];
    const bool a_in = a.z >= kNearPlane;
    const bool b_in = b.z >= kNearPlane;
    if (a_in) clipped.push_back(a);
    if (a_in != b_in) {
      const double t = (kNearPlane - a.z) / (b.z - a.z);
      clipped.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), kNearPlane});
    }
  }
  if (clipped.size() < 3) return;
  std::vector<cv::Point> pixels;
  pixels.reserve(clipped.size());
  constexpr double kLimit = 1e5;  // keeps near-plane points inside int range
  for (const Vector3& point : clipped) {
    const double u = std::clamp(view.centre_x + view.focal * point.x / point.z, -kLimit, kLimit);
    const double v = std::clamp(view.centre_y + view.focal * point.y / point.z, -kLimit, kLimit);
    pixels.emplace_back(static_cast<int>(std::lround(u * 16.0)), static_cast<int>(std::lround(v * 16.0)));
  }
  cv::fillConvexPoly(canvas, pixels, bgr, cv::LINE_8, 4);  // 4 fractional bits
}

double distance_to(const View& view, const Vector3& point) {
  return std::hypot(point.x - view.position.x, point.y - view.position.y);
}

/// Fog: the colour fades toward the fog's with distance.
Colour fogged(const Colour& colour, double distance, const Lighting& lighting, const LightModel& model) {
  if (lighting.fog <= 0.0) return colour;
  return mix(colour, model.fog, 1.0 - std::exp(-distance * lighting.fog * 0.025));
}

/// A strip of ground between lateral offsets d0 and d1, from s0 to s1, in pieces short enough for curves.
void ground_strip(cv::Mat& canvas, const View& view, const Road& road, double s0, double s1, double d0, double d1,
                  const Colour& colour, const Lighting& lighting, const LightModel& model) {
  for (double s = s0; s < s1;) {
    const double curvature = std::abs(road.curvature_at(s));
    const double step = std::min(s1 - s, curvature > 1e-4 ? std::clamp(0.05 / curvature, 1.0, 8.0) : 40.0);
    const Pose2 a = road.pose_at(s, d0), b = road.pose_at(s, d1), c = road.pose_at(s + step, d1),
                d = road.pose_at(s + step, d0);
    const Pose2 middle = road.pose_at(s + 0.5 * step, 0.5 * (d0 + d1));
    const double distance = distance_to(view, {middle.x, middle.y, 0.0});
    fill_polygon(canvas, view, {{a.x, a.y, 0.0}, {b.x, b.y, 0.0}, {c.x, c.y, 0.0}, {d.x, d.y, 0.0}},
                 to_bgr(fogged(scale(colour, model.daylight), distance, lighting, model)));
    s += step;
  }
}

void draw_road(cv::Mat& canvas, const View& view, const World& world, const LightModel& model) {
  const Road& road = world.road;
  const Lighting& lighting = world.lighting;
  const double s0 = world.ego.s - kDrawBehind;
  const double s1 = world.ego.s + kDrawAhead;
  const double right = road.right_edge();
  const double left = road.left_edge();
  const Colour sidewalk{0.62, 0.61, 0.58}, shoulder{0.36, 0.36, 0.36}, asphalt{0.24, 0.24, 0.25};
  const Colour white{0.92, 0.92, 0.9}, yellow{0.95, 0.78, 0.15};
  ground_strip(canvas, view, road, s0, s1, right - Road::kShoulder - Road::kSidewalk, right - Road::kShoulder, sidewalk,
               lighting, model);
  ground_strip(canvas, view, road, s0, s1, left + Road::kShoulder, left + Road::kShoulder + Road::kSidewalk, sidewalk,
               lighting, model);
  ground_strip(canvas, view, road, s0, s1, right - Road::kShoulder, right, shoulder, lighting, model);
  ground_strip(canvas, view, road, s0, s1, left, left + Road::kShoulder, shoulder, lighting, model);
  ground_strip(canvas, view, road, s0, s1, right, left, asphalt, lighting, model);
  // Markings: solid edges, a double yellow centre line, dashed lines between lanes of one direction.
  ground_strip(canvas, view, road, s0, s1, right + 0.1, right + 0.25, white, lighting, model);
  ground_strip(canvas, view, road, s0, s1, left - 0.25, left - 0.1, white, lighting, model);
  if (road.lanes_backward() > 0) {
    ground_strip(canvas, view, road, s0, s1, -0.3, -0.15, yellow, lighting, model);
    ground_strip(canvas, view, road, s0, s1, 0.15, 0.3, yellow, lighting, model);
  }
  const double first_dash = std::floor(s0 / 12.0) * 12.0;
  auto dashed = [&](double d) {
    for (double s = first_dash; s < s1; s += 12.0) {
      ground_strip(canvas, view, road, s, s + 3.0, d - 0.075, d + 0.075, white, lighting, model);
    }
  };
  for (int lane = 1; lane < road.lanes_forward(); ++lane) dashed(right + lane * road.lane_width());
  for (int lane = 1; lane < road.lanes_backward(); ++lane) dashed(lane * road.lane_width());
}

/// An oriented box: centre on the road at (s, d), lifted by `base`, with the road's heading (plus pi if reversed).
struct Box {
  std::array<Vector3, 8> corners;  // bottom 0-3, top 4-7, counter-clockwise from rear right
  Colour colour;
  bool emissive = false;
  double distance = 0.0;
};

Box make_box(const Road& road, double s, double d, double length, double width, double height, double base,
             bool reversed, const Colour& colour, bool emissive, const View& view) {
  const Pose2 centre = road.pose_at(s, d);
  const double heading = centre.heading + (reversed ? std::numbers::pi : 0.0);
  const double c = std::cos(heading), n = std::sin(heading);
  const double hl = 0.5 * length, hw = 0.5 * width;
  const std::array<std::pair<double, double>, 4> footprint = {{{-hl, -hw}, {hl, -hw}, {hl, hw}, {-hl, hw}}};
  Box box;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto [along, across] = footprint[i];
    const double x = centre.x + along * c - across * n;
    const double y = centre.y + along * n + across * c;
    box.corners[i] = {x, y, base};
    box.corners[i + 4] = {x, y, base + height};
  }
  box.colour = colour;
  box.emissive = emissive;
  box.distance = distance_to(view, {centre.x, centre.y, 0.0});
  return box;
}

void draw_box(cv::Mat& canvas, const View& view, const Box& box, const Lighting& lighting, const LightModel& model) {
  // Faces: 4 sides and the top, each with its outward normal, for culling and shading.
  static constexpr std::array<std::array<int, 4>, 5> kFaces = {
      {{0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}, {4, 5, 6, 7}}};
  const Vector3 sun{0.4, 0.3, 0.87};
  for (const auto& face : kFaces) {
    const Vector3& a = box.corners[static_cast<std::size_t>(face[0])];
    const Vector3& b = box.corners[static_cast<std::size_t>(face[1])];
    const Vector3& c = box.corners[static_cast<std::size_t>(face[2])];
    const Vector3 u{b.x - a.x, b.y - a.y, b.z - a.z}, v{c.x - a.x, c.y - a.y, c.z - a.z};
    Vector3 normal{u.y * v.z - u.z * v.y, u.z * v.x - u.x * v.z, u.x * v.y - u.y * v.x};
    const double length = std::sqrt(normal.x * normal.x + normal.y * normal.y + normal.z * normal.z);
    if (length < 1e-9) continue;
    normal = {normal.x / length, normal.y / length, normal.z / length};
    const Vector3 to_camera_vector{view.position.x - a.x, view.position.y - a.y, view.position.z - a.z};
    if (normal.x * to_camera_vector.x + normal.y * to_camera_vector.y + normal.z * to_camera_vector.z <= 0.0) continue;
    Colour colour = box.colour;
    if (!box.emissive) {
      const double diffuse = std::max(0.0, normal.x * sun.x + normal.y * sun.y + normal.z * sun.z);
      colour = scale(colour, model.daylight * (0.55 + 0.45 * diffuse));
    }
    colour = fogged(colour, box.distance, lighting, model);
    std::vector<Vector3> points;
    for (int index : face) points.push_back(box.corners[static_cast<std::size_t>(index)]);
    fill_polygon(canvas, view, points, to_bgr(colour));
  }
}

/// The boxes that make up one actor: its body, and its stripe, lights or stop arm.
void attached_boxes(const World& world, const Actor& actor, const View& view, std::vector<Box>& boxes,
                    std::vector<Box>& free_boxes) {
  const Road& road = world.road;
  const bool reversed = actor.oncoming;
  const bool flash_phase = std::fmod(world.time * 4.0, 2.0) < 1.0;  // 2 Hz flashing
  const double ground_clearance = actor.kind == ActorKind::building || actor.kind == ActorKind::cone ||
                                          actor.kind == ActorKind::barrel || actor.kind == ActorKind::arrow_board
                                      ? 0.0
                                      : 0.25;
  const double body_height = actor.height - ground_clearance;
  const std::size_t body = boxes.size();
  boxes.push_back(make_box(road, actor.s, actor.d, actor.length, actor.width, body_height, ground_clearance, reversed,
                           actor.body, false, view));
  // Attachments are drawn right after their body, whatever their own distance.
  struct AttachOrder {
    std::vector<Box>& boxes;
    std::size_t body;
    ~AttachOrder() {
      for (std::size_t i = body + 1; i < boxes.size(); ++i) {
        boxes[i].distance = boxes[body].distance - 1e-3 * static_cast<double>(i - body);
      }
    }
  } attach_order{boxes, body};
  const bool vehicle = actor.kind != ActorKind::building && actor.kind != ActorKind::cone &&
                       actor.kind != ActorKind::barrel && actor.kind != ActorKind::arrow_board;
  if (vehicle) {  // the windows: a band of dark glass round the upper body
    const double glass_base = ground_clearance + 0.62 * body_height;
    boxes.push_back(make_box(road, actor.s, actor.d, actor.length * 0.92 + 0.02, actor.width + 0.02, 0.24 * body_height,
                             glass_base, reversed, {0.12, 0.14, 0.17}, false, view));
  }
  if (actor.kind == ActorKind::building) {  // rows of windows on the facade facing the road
    const double side = actor.d < 0.0 ? 1.0 : -1.0;
    for (double floor = 1.2; floor + 1.2 < actor.height; floor += 3.0) {
      boxes.push_back(make_box(road, actor.s, actor.d + side * (0.5 * actor.width + 0.01), actor.length * 0.85, 0.02,
                               1.2, floor, false, scale(actor.body, 0.45), false, view));
    }
  }
  if (actor.has_stripe) {
    const bool cone_like = actor.kind == ActorKind::cone || actor.kind == ActorKind::barrel;
    const double band_base = cone_like ? 0.55 * actor.height : ground_clearance + 0.45 * body_height;
    const double band = cone_like ? 0.15 * actor.height : 0.15 * body_height;
    boxes.push_back(make_box(road, actor.s, actor.d, actor.length + 0.02, actor.width + 0.02, band, band_base, reversed,
                             actor.stripe, false, view));
  }
  const double direction = reversed ? -1.0 : 1.0;
  if (is_emergency_vehicle(actor.kind)) {  // the light bar: red and blue, alternating when on
    const Colour off{0.35, 0.35, 0.38};
    const Colour red = actor.lights_on && flash_phase ? Colour{1.0, 0.1, 0.05} : off;
    const Colour blue = actor.lights_on && !flash_phase ? Colour{0.1, 0.3, 1.0} : off;
    const double along = actor.s + direction * 0.25 * actor.length;
    boxes.push_back(make_box(road, along, actor.d - 0.25 * actor.width, 0.35, 0.45 * actor.width, 0.22, actor.height,
                             reversed, red, actor.lights_on, view));
    boxes.push_back(make_box(road, along, actor.d + 0.25 * actor.width, 0.35, 0.45 * actor.width, 0.22, actor.height,
                             reversed, blue, actor.lights_on, view));
  }
  if (actor.kind == ActorKind::school_bus) {
    // Red warning lights on the front and rear faces, near the top,
    // alternating; dark amber when off. They and the stop arm keep their own
    // distance in the painter's order, so the body hides the far ones.
    const Colour off{0.35, 0.25, 0.05};
    for (int end = 0; end < 2; ++end) {
      for (int side = 0; side < 2; ++side) {
        const bool lit = actor.lights_on && (flash_phase == (side == 0));
        const double along = actor.s + (end == 0 ? 1.0 : -1.0) * (0.5 * actor.length + 0.06);
        const double across = actor.d + (side == 0 ? -0.35 : 0.35) * actor.width;
        free_boxes.push_back(make_box(road, along, across, 0.1, 0.35, 0.25, actor.height - 0.45, reversed,
                                      lit ? Colour{1.0, 0.05, 0.05} : off, lit, view));
      }
    }
    if (actor.stop_arm_out) {  // the stop sign swung out on the driver's side
      const double side = reversed ? -1.0 : 1.0;
      free_boxes.push_back(make_box(road, actor.s + direction * 0.3 * actor.length,
                                    actor.d + side * (0.5 * actor.width + 0.45), 0.08, 0.75, 0.75, 1.3, reversed,
                                    {0.9, 0.05, 0.05}, false, view));
    }
  }
  if (actor.kind == ActorKind::arrow_board) {  // a flashing yellow arrow on the black board
    const Colour arrow = actor.lights_on && flash_phase ? Colour{1.0, 0.85, 0.1} : Colour{0.25, 0.22, 0.05};
    boxes.push_back(make_box(road, actor.s - 0.22, actor.d, 0.05, 0.7 * actor.width, 0.5, 1.6, false, arrow,
                             actor.lights_on && flash_phase, view));
  }
}

void actor_boxes(const World& world, const Actor& actor, const View& view, std::vector<Box>& boxes) {
  std::vector<Box> free_boxes;  // parts sorted by their own distance: the body may hide them
  attached_boxes(world, actor, view, boxes, free_boxes);
  boxes.insert(boxes.end(), free_boxes.begin(), free_boxes.end());
}

void draw_sky_and_ground(cv::Mat& canvas, const View& view, const LightModel& model) {
  const int horizon = std::clamp(static_cast<int>(view.centre_y), 0, canvas.rows);
  for (int row = 0; row < horizon; ++row) {
    const double t = static_cast<double>(row) / std::max(1, horizon);
    canvas.row(row).setTo(to_bgr(mix(model.sky_top, model.sky_horizon, t)));
  }
  if (horizon < canvas.rows) canvas.rowRange(horizon, canvas.rows).setTo(to_bgr(model.ground));
}

void add_weather_and_noise(cv::Mat& image, const Lighting& lighting, std::uint64_t seed) {
  cv::RNG rng(seed);
  if (lighting.rain > 0.0) {  // streaks
    const int streaks = static_cast<int>(lighting.rain * image.cols * 0.6);
    for (int i = 0; i < streaks; ++i) {
      const cv::Point start(rng.uniform(0, image.cols), rng.uniform(0, image.rows));
      cv::line(image, start, start + cv::Point(rng.uniform(-1, 2), rng.uniform(3, 7)), cv::Scalar(200, 200, 200), 1,
               cv::LINE_AA);
    }
  }
  cv::Mat noise(image.size(), CV_16SC3);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, lighting.noise_sigma * (1.0 + lighting.rain));
  cv::Mat scaled;
  image.convertTo(scaled, CV_16SC3, lighting.exposure);
  scaled += noise;
  scaled.convertTo(image, CV_8UC3);
}

}  // namespace

std::vector<CameraMount> camera_mounts(const std::array<double, 4>& fov) {
  const double half_pi = std::numbers::pi / 2.0;
  return {{"front", 1.8, 0.0, 1.4, 0.0, fov[0]},
          {"left", 0.6, 0.9, 1.4, half_pi, fov[1]},
          {"right", 0.6, -0.9, 1.4, -half_pi, fov[2]},
          {"rear", -1.0, 0.0, 1.4, std::numbers::pi, fov[3]}};
}

std::vector<CameraMount> default_camera_mounts() { return camera_mounts(kDefaultFieldsOfView); }

Renderer::Renderer(int width, int height) : width_(width), height_(height) {}

double Renderer::focal_length(const CameraMount& mount) const {
  return 0.5 * width_ / std::tan(0.5 * mount.horizontal_fov_deg * std::numbers::pi / 180.0);
}

void Renderer::render(const World& world, const CameraMount& mount, std::uint64_t noise_seed, cv::Mat& image) const {
  const Ego& ego = world.ego;
  const Pose2 ego_pose = world.road.pose_at(ego.s, ego.d);
  const double heading = ego_pose.heading + ego.heading_offset;
  View view;
  view.position = {ego_pose.x + mount.forward * std::cos(heading) - mount.left * std::sin(heading),
                   ego_pose.y + mount.forward * std::sin(heading) + mount.left * std::cos(heading), mount.up};
  view.cos_yaw = std::cos(heading + mount.yaw);
  view.sin_yaw = std::sin(heading + mount.yaw);
  view.focal = focal_length(mount) * kSupersample;
  view.centre_x = 0.5 * width_ * kSupersample;
  view.centre_y = 0.5 * height_ * kSupersample;

  const LightModel model = light_model(world.lighting);
  cv::Mat canvas(height_ * kSupersample, width_ * kSupersample, CV_8UC3);
  draw_sky_and_ground(canvas, view, model);
  draw_road(canvas, view, world, model);
  std::vector<Box> boxes;
  for (const Actor& actor : world.actors) {
    const double along = actor.s - ego.s;
    if (along < -kDrawBehind || along > kDrawAhead) continue;
    actor_boxes(world, actor, view, boxes);
  }
  // Painter's algorithm: far boxes first, near ones over them.
  std::stable_sort(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) { return a.distance > b.distance; });
  for (const Box& box : boxes) draw_box(canvas, view, box, world.lighting, model);
  cv::resize(canvas, image, cv::Size(width_, height_), 0.0, 0.0, cv::INTER_AREA);
  add_weather_and_noise(image, world.lighting, noise_seed);
}

}  // namespace lsre::sim
