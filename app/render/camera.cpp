#include "camera.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace spheremap {

namespace {

// The unit sphere fits into the narrower of the two fields of view with this margin.
constexpr float kMargin = 1.12f;

}  // namespace

float nearestDistanceScale() { return 1.0f / kMargin; }

View makeView(const CameraSettings& camera, float aspect, const ObjectPose& pose)
{
    const float halfVertical = glm::radians(camera.fovDegrees) * 0.5f;
    const float halfHorizontal = std::atan(std::tan(halfVertical) * aspect);
    const float halfFov = std::min(halfVertical, halfHorizontal);

    View view;
    view.orthographic = camera.orthographic;
    const float scale = std::max(pose.distanceScale, nearestDistanceScale());
    view.distance = camera.orthographic ? 3.0f : scale * kMargin / std::sin(halfFov);
    glm::mat4 model = glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 0.0f, -view.distance));
    model = model * glm::mat4_cast(pose.handTurn);  // about the camera's axes, through the object's centre
    model = glm::rotate(model, glm::radians(camera.tiltDegrees), glm::vec3(1, 0, 0));
    model = glm::rotate(model, glm::radians(pose.angleDegrees), glm::vec3(0, 1, 0));
    view.modelView = model;  // the camera is the eye space's origin: view = identity
    view.normalMatrix = glm::transpose(glm::inverse(glm::mat3(model)));

    // Near and far hug the unit sphere, so a 16-bit depth buffer is plenty.
    const float nearPlane = view.distance - 1.5f, farPlane = view.distance + 1.5f;
    if (camera.orthographic) {
        // Farther, orthographically: more of the plane in view.
        const float halfWidth = std::max(1.0f, aspect) * std::max(scale, 1.0f), halfHeight = halfWidth / aspect;
        view.projection = glm::ortho(-halfWidth, halfWidth, -halfHeight, halfHeight, nearPlane, farPlane);
    } else {
        view.projection = glm::perspective(2.0f * halfVertical, aspect, nearPlane, farPlane);
    }
    return view;
}

View makeTurnedView(const CameraSettings& camera, glm::ivec2 framebuffer, const ObjectPose& pose, int rotationDegrees)
{
    const bool sideways = rotationDegrees == 90 || rotationDegrees == 270;
    const float aspect = sideways ? float(framebuffer.y) / float(framebuffer.x) : float(framebuffer.x) / float(framebuffer.y);
    View view = makeView(camera, aspect, pose);
    // Clockwise on screen is a negative turn of clip space about z (winding is kept);
    // exact quarter turns, so 90 is a true transpose of the pixels, not nearly one.
    const int quarter = ((rotationDegrees / 90) % 4 + 4) % 4;
    const float cosines[] = {1, 0, -1, 0}, sines[] = {0, -1, 0, 1};
    glm::mat4 turn(1.0f);
    turn[0] = glm::vec4(cosines[quarter], sines[quarter], 0, 0);
    turn[1] = glm::vec4(-sines[quarter], cosines[quarter], 0, 0);
    view.projection = turn * view.projection;
    return view;
}

}  // namespace spheremap
