// Camera views of a level for the preview: a pinhole camera from a position towards a target,
// the `--camera X,Y,Z:TX,TY,TZ` text, the checks that refuse a camera (exit 2), and the default
// views: one per room at eye height, looking across the room's longest diagonal.
#pragma once
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene.hpp"

namespace pp {

class EmbreeScene;

struct Camera {
    glm::vec3 position{0.0f}, target{0.0f, 0.0f, 1.0f};
    std::string label; ///< "room 2", "--camera 1" for messages and the report
};

/// The rays of a camera: a pinhole with horizontal field of view fovDeg, +Y up (a camera that
/// looks straight up or down takes +Z as its up).
struct Pinhole {
    Pinhole(const Camera& c, int width, int height, float fovDeg = 75.0f);
    glm::vec3 origin;
    /// Unit direction through image position (px, py) in pixels from the top left.
    glm::vec3 ray(float px, float py) const;
    /// The angular width of one pixel at the image centre (radians).
    float pixelAngle;

  private:
    glm::vec3 forward_, right_, up_;
    float halfW_, halfH_, width_, height_;
};

/// "X,Y,Z:TX,TY,TZ"; InputError naming the option and what was expected.
Camera parseCamera(const std::string& text, const std::string& label);

/// Throws InputError (exit 2) for a camera whose numbers are not finite, whose target is its
/// position, or that stands inside geometry (DESIGN.md §7's inside test).
void checkCamera(const Camera& c, const Scene& scene, const EmbreeScene& embree);

/// The rooms of the default views: the scene file's `room` shapes wide enough to stand in
/// (every horizontal side at least minSide metres: doorway connectors are left out), in file
/// order; empty for a mesh-only level. One small function so that a shared room segmentation can
/// replace it.
std::vector<Box> sceneRooms(const Scene& scene, float minSide = 1.5f);

/// Rooms for a level without `room` shapes: the distinct boxes given (the placement's projection
/// boxes, which are fitted to the walls around each probe), each horizontal side at least minSide.
std::vector<Box> roomsFromBoxes(const std::vector<Box>& boxes, float minSide = 1.5f);

/// One view per room (at most maxViews, 0: all): from near one corner at eye height (1.6 m above
/// the floor under it; from a player start that lies in the room when the scene has one) towards
/// the opposite corner of the room's floor diagonal, a little below eye height so that the floor
/// shows. A corner blocked by furniture moves along the diagonal until the camera is clear.
std::vector<Camera> defaultViews(const std::vector<Box>& rooms, const Scene& scene, const EmbreeScene& embree,
                                 size_t maxViews);

} // namespace pp
