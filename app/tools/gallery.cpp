#include "gallery.hpp"

namespace spheremap {

std::vector<std::string> renderGallery(Session& session, const std::filesystem::path& folder, long frame)
{
    // The same angle the loop would reach at this frame, with the fixed timestep.
    Show show(1, session.settings.rotationSpeed);
    show.advance(double(frame) / session.settings.fps);
    std::vector<std::string> paths;
    for (int environment = 0; environment < session.stage->environmentCount(); ++environment)
        for (const bool roughness : {false, true}) {
            const ShowState state{environment, roughness, false, show.state().angleDegrees};
            session.stage->draw(state, session.size());
            const auto path = folder / (session.stage->environmentName(environment) +
                                        (roughness ? "-rough.png" : "-mirror.png"));
            writeImage(path, readPixels(*session.gl, session.size()));
            paths.push_back(path.string());
        }
    return paths;
}

}  // namespace spheremap
