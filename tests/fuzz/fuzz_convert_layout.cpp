// Fuzz target for convert's input layouts: the bytes make a small float picture (its width
// and height from the first two bytes, 1 to 64 each; a layout from the third; a mirror
// ball's circle from the next three; the rest its texels, as floats, NaN and infinity
// included), which goes the way convert takes it: sanitized, the layout checked against
// the shape (layoutFits, layoutFromShape), the faces cut from a cross or strip, the
// environment made and a 16x16 sharp map rendered, exposed and encoded. Only InputError
// may come out; a crash, a sanitizer report or a read outside the picture is a finding.
#include <cstddef>
#include <cstdint>
#include <algorithm>
#include <cstring>
#include <memory>

#include "convert.hpp"
#include "errors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace spheremap;
    if (size < 6) return 0;
    static const PanoramaLayout layouts[] = {PanoramaLayout::Auto,          PanoramaLayout::Equirect,
                                             PanoramaLayout::CrossHorizontal, PanoramaLayout::CrossVertical,
                                             PanoramaLayout::StripHorizontal, PanoramaLayout::StripVertical,
                                             PanoramaLayout::MirrorBall,    PanoramaLayout::Cross,
                                             PanoramaLayout::Strip};
    FloatImage image;
    image.width = 1 + data[0] % 64, image.height = 1 + data[1] % 64, image.hdr = true;
    const PanoramaLayout asked = layouts[data[2] % (sizeof layouts / sizeof layouts[0])];
    const BallCircle circle{{float(data[3] % 80), float(data[4] % 80)}, float(data[5] % 80)};
    image.rgb.assign(std::size_t(image.width) * image.height * 3, 0.5f);
    const std::size_t bytes = std::min((size - 6) / sizeof(float) * sizeof(float), image.rgb.size() * sizeof(float));
    std::memcpy(image.rgb.data(), data + 6, bytes);
    try {
        sanitizeHdr(image);
        // The layout as convert chooses it (convert_command.cpp's chooseLayout and loadWorld):
        // one asked for must fit the shape; a ball with its circle given (odd third byte) may
        // be any shape, its circle inside the photo.
        const PanoramaLayout shape = layoutFromShape(image.width, image.height);
        const bool circleGiven = asked == PanoramaLayout::MirrorBall && data[2] % 2 == 1;
        PanoramaLayout layout = asked == PanoramaLayout::Auto ? shape : asked;
        if (!circleGiven && !layoutFits(layout, image.width, image.height)) return 0;  // convert refuses it
        if (layout == PanoramaLayout::Cross || layout == PanoramaLayout::Strip) layout = shape;  // the way round it fits
        const BallCircle ball =
            circleGiven ? circle : BallCircle{{image.width / 2.0f, image.height / 2.0f}, std::min(image.width, image.height) / 2.0f};
        if (layout == PanoramaLayout::MirrorBall &&
            (ball.radius < 0.5f || ball.centre.x - ball.radius < -0.5f || ball.centre.y - ball.radius < -0.5f ||
             ball.centre.x + ball.radius > image.width + 0.5f || ball.centre.y + ball.radius > image.height + 0.5f))
            return 0;  // convert refuses a circle outside the photo
        std::unique_ptr<Environment> world;
        if (layout == PanoramaLayout::Equirect) world = equirectEnvironment(image);
        else if (layout == PanoramaLayout::MirrorBall) world = mirrorBallEnvironment(image, ball);
        else if (layout != PanoramaLayout::Auto) world = cubeEnvironment(facesFromLayout(image, layout));
        if (!world) return 0;
        ConvertOptions options;
        options.size = 16, options.threads = 1;
        const LinearMap sharp = renderSharpMap(*world, options);
        encodeMap(sharp, true, autoExposureEV(sharp));
    } catch (const InputError&) {
    }
    return 0;
}
