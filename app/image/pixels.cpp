#include "pixels.hpp"

#include <algorithm>

namespace spheremap {

glm::vec4 Image::sample(glm::vec2 st) const
{
    // GL_LINEAR with CLAMP_TO_EDGE: texel centres at (i + 0.5) / width.
    const float x = std::clamp(st.x * width - 0.5f, 0.0f, float(width - 1));
    const float y = std::clamp(st.y * height - 0.5f, 0.0f, float(height - 1));
    const int x0 = int(x), y0 = int(y);
    const int x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
    const float fx = x - x0, fy = y - y0;
    auto at = [&](int px, int py) {
        const std::uint8_t* p = pixel(px, py);
        return glm::vec4(p[0], p[1], p[2], p[3]) / 255.0f;
    };
    return glm::mix(glm::mix(at(x0, y0), at(x1, y0), fx), glm::mix(at(x0, y1), at(x1, y1), fx), fy);
}

}  // namespace spheremap
