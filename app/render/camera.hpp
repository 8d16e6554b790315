// The stationary camera and the turning object: the matrices both the GPU and the CPU
// checks use. The camera sits at the origin looking down -z; the object, scaled to the
// unit sphere, turns about its y axis at a fixed tilt, a few units in front of it.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace spheremap {

struct CameraSettings {
    bool orthographic = false;  // orthographic: the unit sphere exactly fills the height
    float fovDegrees = 35.0f;   // vertical field of view (perspective)
    float tiltDegrees = 20.0f;  // the object leans towards the camera by this much
};

struct View {
    glm::mat4 modelView{1.0f};
    glm::mat4 projection{1.0f};
    glm::mat3 normalMatrix{1.0f};  // inverse-transpose of modelView's 3x3
    bool orthographic = false;
    float distance = 0.0f;  // camera to object centre
};

// Where the object is: its own turn about its (tilted) y axis, a visitor's turn about the
// camera's axes on top, and its distance as a multiple of the one that fits it on screen.
struct ObjectPose {
    float angleDegrees = 0.0f;
    glm::quat handTurn{1.0f, 0.0f, 0.0f, 0.0f};
    float distanceScale = 1.0f;
};

// The nearest distanceScale that keeps the whole unit sphere on screen.
float nearestDistanceScale();

// aspect = width / height.
View makeView(const CameraSettings& camera, float aspect, const ObjectPose& pose);
inline View makeView(const CameraSettings& camera, float aspect, float angleDegrees)
{
    return makeView(camera, aspect, ObjectPose{angleDegrees});
}

// The same picture turned clockwise on the screen by 0, 90, 180 or 270 degrees, for
// portrait kiosks: done in rendering, so it works on every display driver.
// `framebuffer` is the physical size; the picture is composed for the turned one.
View makeTurnedView(const CameraSettings& camera, glm::ivec2 framebuffer, const ObjectPose& pose, int rotationDegrees);

}  // namespace spheremap
