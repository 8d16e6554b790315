#include "scaled_target.hpp"

#include <chrono>
#include <string>

#include "log.hpp"

namespace spheremap {

glm::ivec2 ScaledTarget::sizeFor(glm::ivec2 viewport)
{
    const RenderScale& scale = scale_;
    if (!display_ || display_->renderScaleApplied()) return viewport;
    if (!scale.automatic) return renderSizeFor(viewport, scale, scale.factor);
    // Auto: the interval since the last frame began, against the refresh.
    using namespace std::chrono;
    const double now = duration<double>(steady_clock::now().time_since_epoch()).count();
    const double refresh = display_->refreshHz();
    if (lastFrameSeconds_ >= 0 && refresh > 0) autoScale_.frame(now - lastFrameSeconds_, 1.0 / refresh);
    lastFrameSeconds_ = now;
    return renderSizeFor(viewport, scale, autoScale_.factor());
}

void ScaledTarget::draw(Renderer& renderer, glm::ivec2 viewport, const std::function<void(glm::ivec2)>& drawScene)
{
    const glm::ivec2 size = sizeFor(viewport);
    if (size == viewport) {
        drawScene(viewport);
        return;
    }
    const GlApi& gl = renderer.gl();
    GLint target = 0;  // the display's framebuffer (0 on a window, the offscreen one headless)
    gl.GetIntegerv(GL_FRAMEBUFFER_BINDING, &target);
    if (!scaled_ || scaled_->size() != size) {
        scaled_.emplace(gl, size);
        gl.BindTexture(GL_TEXTURE_2D, scaled_->colour().get());
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        logInfo("render scale: drawing at " + std::to_string(size.x) + "x" + std::to_string(size.y) + ", upscaled to " +
                std::to_string(viewport.x) + "x" + std::to_string(viewport.y) + " by a GL pass");
    }
    scaled_->bind();
    drawScene(size);
    gl.BindFramebuffer(GL_FRAMEBUFFER, GLuint(target));
    renderer.drawQuad(scaled_->colour(), viewport);  // linear filtering does the upscale
}

}  // namespace spheremap
