// The render scale in use: with a scale the display does not apply itself (a scaling
// plane), the scene is drawn into a framebuffer of the scaled size and a GL pass upscales
// it to the viewport; `auto` picks the scale from the frame intervals (AutoScale).
#pragma once

#include <functional>
#include <optional>

#include <glm/glm.hpp>

#include "display.hpp"
#include "gl_objects.hpp"
#include "render_scale.hpp"
#include "renderer.hpp"

namespace spheremap {

class ScaledTarget {
public:
    // The display drawn on; without one (tests), no scaling.
    void showOn(const Display& display) { display_ = &display; }
    void setScale(const RenderScale& scale) { scale_ = scale; }
    // Draws the scene (drawScene(size) at the size to draw at) for a viewport of
    // `viewport` pixels, through the scaled framebuffer when the size is smaller.
    void draw(Renderer& renderer, glm::ivec2 viewport, const std::function<void(glm::ivec2 size)>& drawScene);

private:
    glm::ivec2 sizeFor(glm::ivec2 viewport);

    const Display* display_ = nullptr;
    RenderScale scale_;
    std::optional<Framebuffer> scaled_;  // the scene at the render scale, before the upscale
    AutoScale autoScale_;
    double lastFrameSeconds_ = -1;
};

}  // namespace spheremap
