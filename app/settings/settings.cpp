#include "settings.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

#include <fcntl.h>
#include <sys/stat.h>
#include <toml++/toml.h>
#include <unistd.h>

#include "image.hpp"
#include "render_scale.hpp"

namespace spheremap {

namespace {

std::string typeName(const toml::node& node)
{
    switch (node.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "true/false";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date or time";
    }
}

// Walks one table, checking each key's type; remembers which keys it has seen so the
// unknown ones can be reported.
// A mistake is recorded and the key keeps the value it had (its default); reading goes on.
class Reader {
public:
    Reader(const toml::table& table, std::string prefix, const std::filesystem::path& origin,
           std::vector<SettingsMistake>& mistakes)
        : table_(table), prefix_(std::move(prefix)), origin_(origin), mistakes_(mistakes) {}

    void mistake(const toml::node& node, const std::string& key, const std::string& what,
                 const char* fallback = "using its default")
    {
        mistakes_.push_back({origin_.string() + ":" + std::to_string(node.source().begin.line) + ": " + prefix_ + key +
                                 ": " + what,
                             fallback, int(node.source().begin.line)});
        ++valueMistakes_;
    }
    // Mistakes in values (not unknown keys): a [[buttons]] or [[environments]] entry with
    // one is left out.
    int valueMistakes() const { return valueMistakes_; }

    const toml::node* find(const std::string& key)
    {
        known_.push_back(key);
        return table_.get(key);
    }

    void number(const std::string& key, double& out, double min, double max)
    {
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_number()) return mistake(*node, key, "expected a number, got " + typeName(*node));
        const double value = node->value<double>().value_or(0.0);
        if (!(value >= min && value <= max))  // so that nan is out of range too
            return mistake(*node, key, "expected a number from " + format(min) + " to " + format(max) +
                                           ", got " + format(value));
        out = value;
    }
    void number(const std::string& key, float& out, double min, double max)
    {
        double value = out;
        number(key, value, min, max);
        out = float(value);
    }
    // `step`: the value must be a multiple of it (rotation: 90).
    void integer(const std::string& key, int& out, int min, int max, int step = 1)
    {
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_integer()) return mistake(*node, key, "expected an integer, got " + typeName(*node));
        const auto value = node->value<std::int64_t>().value_or(0);
        if (value < min || value > max || value % step != 0) {
            std::string expected = "expected an integer from " + std::to_string(min) + " to " + std::to_string(max);
            if (step != 1) {
                expected = "expected ";
                for (int v = min; v <= max; v += step)
                    expected += std::to_string(v) + (v + step > max ? "" : v + 2 * step > max ? " or " : ", ");
            }
            return mistake(*node, key, expected + ", got " + std::to_string(value));
        }
        out = int(value);
    }
    void boolean(const std::string& key, bool& out)
    {
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_boolean()) return mistake(*node, key, "expected true or false, got " + typeName(*node));
        out = node->value<bool>().value_or(false);
    }
    void string(const std::string& key, std::string& out, std::initializer_list<const char*> choices = {})
    {
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_string()) return mistake(*node, key, "expected a string, got " + typeName(*node));
        const std::string value = node->value<std::string>().value_or("");
        if (choices.size() != 0 && std::find(choices.begin(), choices.end(), value) == choices.end()) {
            std::string list;
            for (const char* c : choices) list += (list.empty() ? "" : ", ") + std::string(c);
            return mistake(*node, key, "expected one of " + list + ", got '" + value + "'");
        }
        out = value;
    }
    void path(const std::string& key, std::filesystem::path& out)
    {
        std::string text;
        string(key, text);
        if (!text.empty()) out = origin_.parent_path() / text;  // relative to the file
    }
    void colour(const std::string& key, glm::vec3& out)
    {
        const toml::node* node = find(key);
        if (!node) return;
        const toml::array* array = node->as_array();
        if (!array || array->size() != 3 || !allNumbers(*array))
            return mistake(*node, key, "expected [red, green, blue] with numbers from 0 to 1");
        glm::vec3 colour;
        for (int i = 0; i < 3; ++i) {
            const double c = (*array)[std::size_t(i)].value<double>().value_or(-1.0);
            if (!(c >= 0.0 && c <= 1.0)) return mistake(*node, key, "expected colour values from 0 to 1");
            colour[i] = float(c);
        }
        out = colour;
    }

    // Every key not asked about is a mistake (a typo most likely): say so, and ignore it.
    void rejectUnknown()
    {
        const int before = valueMistakes_;
        for (const auto& [key, node] : table_) {
            const std::string name(key.str());
            if (std::find(known_.begin(), known_.end(), name) != known_.end()) continue;
            std::string list;
            for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
            mistake(node, name, "unknown key (known here: " + list + ")", "ignored");
        }
        valueMistakes_ = before;
    }

private:
    static bool allNumbers(const toml::array& array)
    {
        for (const auto& e : array)
            if (!e.is_number()) return false;
        return true;
    }
    static std::string format(double v)
    {
        std::ostringstream out;
        out << v;
        return out.str();
    }

    const toml::table& table_;
    std::string prefix_;
    const std::filesystem::path& origin_;
    std::vector<SettingsMistake>& mistakes_;
    std::vector<std::string> known_;
    int valueMistakes_ = 0;
};

// Reads `key` as an array of strings, if present.
void stringList(Reader& reader, const std::string& key, std::vector<std::string>& out)
{
    const toml::node* node = reader.find(key);
    if (!node) return;
    const toml::array* array = node->as_array();
    if (!array || (!array->empty() && !array->is_homogeneous(toml::node_type::string)))
        return reader.mistake(*node, key, "expected an array of strings");
    out.clear();
    for (const auto& e : *array) out.push_back(e.value<std::string>().value_or(""));
}

const toml::table* subTable(Reader& reader, const std::string& key)
{
    const toml::node* node = reader.find(key);
    if (!node) return nullptr;
    if (!node->is_table()) {
        reader.mistake(*node, key, "expected a table ([" + key + "]), got " + typeName(*node), "its keys use their defaults");
        return nullptr;
    }
    return node->as_table();
}

// The node a mistake is about: the key's own line when it is there, else its table's.
const toml::node& keyNode(const toml::table& table, const char* key)
{
    const toml::node* node = table.get(key);
    return node ? *node : table;
}

// Raw GPIO contacts bounce (~20 ms on cheap buttons); evdev keys come debounced already
// (by the keyboard's firmware or gpio-keys), so a second stabilisation would only eat
// quick taps; a terminal has no contacts at all.
double defaultDebounce(const std::string& input) { return input.rfind("gpio:", 0) == 0 ? 0.020 : 0.0; }

void readButtons(Reader& top, const std::filesystem::path& origin, Settings& settings,
                 std::vector<SettingsMistake>& mistakes)
{
    const toml::node* node = top.find("buttons");
    if (!node) return;
    const toml::array* array = node->as_array();
    if (!array || !array->is_array_of_tables())
        return top.mistake(*node, "buttons", "expected [[buttons]] tables with input and press or hold",
                           "using the built-in buttons");
    std::vector<ButtonConfig> buttons;
    for (std::size_t i = 0; i < array->size(); ++i) {
        const toml::table& table = *(*array)[i].as_table();
        Reader reader(table, "buttons[" + std::to_string(i) + "].", origin, mistakes);
        constexpr const char* kLeftOut = "that button is left out";
        ButtonConfig button;
        std::string press, hold;
        reader.string("input", button.input);
        reader.string("press", press);
        reader.string("hold", hold);
        button.debounce = defaultDebounce(button.input);
        reader.number("debounce", button.debounce, 0.0, 1.0);
        reader.number("hold_time", button.holdTime, 0.05, 60.0);
        reader.number("repeat", button.repeat, 0.0, 60.0);
        reader.rejectUnknown();
        const bool known = button.input.rfind("KEY_", 0) == 0 || button.input.rfind("BTN_", 0) == 0 ||
                           (button.input.rfind("gpio:", 0) == 0 && button.input.size() > 5) ||
                           (button.input.rfind("tty:", 0) == 0 && button.input.size() == 5);
        if (!known)
            reader.mistake(keyNode(table, "input"), "input", "expected KEY_... (evdev), gpio:LINE or tty:KEY, got '" + button.input + "'", kLeftOut);
        for (auto [text, slot] : {std::pair{&press, &button.press}, std::pair{&hold, &button.hold}}) {
            if (text->empty()) continue;
            *slot = parseAction(*text);
            const char* key = text == &press ? "press" : "hold";
            if (!*slot) reader.mistake(keyNode(table, key), key, "unknown action '" + *text + "' (choose " + actionNames() + ")", kLeftOut);
        }
        if (!button.press && !button.hold && press.empty() && hold.empty())
            reader.mistake(table, "press", "missing (give press, hold or both)", kLeftOut);
        if (button.repeat > 0.0 && button.repeat < 0.01)
            reader.mistake(keyNode(table, "repeat"), "repeat", "expected 0 (no repeat) or at least 0.01 seconds", kLeftOut);
        if (reader.valueMistakes() == 0) buttons.push_back(button);
    }
    // Every entry wrong: the built-in buttons rather than none at all.
    if (!buttons.empty() || array->empty()) settings.input.buttons = buttons;
}

void readInput(Reader& top, const std::filesystem::path& origin, Settings& settings, std::vector<SettingsMistake>& mistakes)
{
    InputSettings& input = settings.input;
    if (const toml::table* table = subTable(top, "input")) {
        Reader reader(*table, "input.", origin, mistakes);
        reader.number("attract_after", input.attractAfter, 0.0, 86400.0);
        reader.number("attract_interval", input.attractInterval, 0.5, 3600.0);
        reader.path("screenshots", input.screenshots);
        reader.rejectUnknown();
    }
    if (const toml::table* table = subTable(top, "evdev")) {
        Reader reader(*table, "evdev.", origin, mistakes);
        stringList(reader, "devices", input.evdevDevices);
        reader.boolean("grab", input.evdevGrab);
        reader.rejectUnknown();
    }
    if (const toml::table* table = subTable(top, "gpio")) {
        Reader reader(*table, "gpio.", origin, mistakes);
        reader.string("chip", input.gpioChip);
        reader.boolean("active_low", input.gpioActiveLow);
        reader.string("bias", input.gpioBias, {"pull-up", "pull-down", "none", "as-is"});
        reader.rejectUnknown();
    }
    readButtons(top, origin, settings, mistakes);
}

// panorama = "hall.hdr", with exposure (EV or "auto"), yaw, pitch and roughness (degrees).
void readPanorama(Reader& reader, const toml::table& table, EnvironmentSource& source)
{
    reader.path("panorama", source.panorama);
    if (const toml::node* exposure = table.get("exposure"); exposure && exposure->is_string()) {
        std::string automatic;
        reader.string("exposure", automatic, {"auto"});
    } else {
        double ev = std::nan("");
        reader.number("exposure", ev, -30.0, 30.0);
        if (!std::isnan(ev)) source.exposure = float(ev);
    }
    reader.number("yaw", source.yaw, -360.0, 360.0);
    reader.number("pitch", source.pitch, -90.0, 90.0);
    reader.number("roughness", source.roughness, 0.5, 90.0);
}

void readEnvironments(Reader& top, const std::filesystem::path& origin, Settings& settings,
                      std::vector<SettingsMistake>& mistakes)
{
    const toml::node* node = top.find("environments");
    if (!node) return;
    const toml::array* array = node->as_array();
    if (!array || !array->is_array_of_tables())
        return top.mistake(*node, "environments", "expected [[environments]] tables with name and image",
                           "using the default environments");
    std::vector<EnvironmentSource> sources;
    for (std::size_t i = 0; i < array->size(); ++i) {
        const toml::table& table = *(*array)[i].as_table();
        Reader reader(table, "environments[" + std::to_string(i) + "].", origin, mistakes);
        EnvironmentSource source;
        reader.string("name", source.name);
        reader.path("image", source.sharp);
        reader.path("blurred", source.blurred);
        readPanorama(reader, table, source);
        reader.rejectUnknown();
        if (source.sharp.empty() && source.panorama.empty() && reader.valueMistakes() == 0)
            reader.mistake(table, "image", "missing (the sphere-map file to show, or a panorama = to convert)",
                           "that environment is left out");
        if (!source.sharp.empty() && !source.panorama.empty())
            reader.mistake(keyNode(table, "panorama"), "panorama", "give either image or panorama, not both", "that environment is left out");
        if (reader.valueMistakes() != 0) continue;
        if (source.name.empty()) source.name = (source.sharp.empty() ? source.panorama : source.sharp).stem().string();
        sources.push_back(source);
    }
    // None usable: the defaults, which at least show something.
    if (!sources.empty()) settings.environments = sources;
}

// [schedule]: monday..sunday (and every_day for the days not named) as "HH:MM-HH:MM",
// "on" or "off"; wake_minutes for a press on a dark screen.
void readSchedule(Reader& top, const std::filesystem::path& origin, Settings& settings,
                  std::vector<SettingsMistake>& mistakes)
{
    const toml::table* table = subTable(top, "schedule");
    if (!table) return;
    Reader reader(*table, "schedule.", origin, mistakes);
    ScheduleSettings& schedule = settings.schedule;
    auto window = [&](const char* key, DayWindow& out) {
        std::string text;
        reader.string(key, text);
        if (text.empty()) return false;
        const auto parsed = parseDayWindow(text);
        if (!parsed) {
            reader.mistake(keyNode(*table, key), key,
                           "expected \"HH:MM-HH:MM\" (on, then off, the same day), \"on\" or \"off\", got '" + text + "'");
            return false;
        }
        out = *parsed;
        return true;
    };
    DayWindow everyDay;
    window("every_day", everyDay);
    static constexpr const char* kDays[] = {"sunday", "monday", "tuesday", "wednesday", "thursday", "friday", "saturday"};
    for (std::size_t day = 0; day < 7; ++day)
        if (!window(kDays[day], schedule.days[day])) schedule.days[day] = everyDay;
    reader.number("wake_minutes", schedule.wakeMinutes, 0.0, 1440.0);
    reader.rejectUnknown();
    // Every day on all day is no schedule at all (the packaged file says so).
    schedule.enabled = std::any_of(schedule.days.begin(), schedule.days.end(), [](const DayWindow& d) { return d != DayWindow{}; });
}

}  // namespace

std::vector<SettingsMistake> loadSettingsText(const std::string& text, const std::filesystem::path& origin,
                                              Settings& settings)
{
    toml::table root;
    try {
        root = toml::parse(text, origin.string());
    } catch (const toml::parse_error& e) {
        // toml++ stops at the first syntax error: nothing after it can be read.
        throw InputError(origin.string() + ":" + std::to_string(e.source().begin.line) +
                         ": not valid TOML: " + std::string(e.description()));
    }
    std::vector<SettingsMistake> mistakes;
    Reader top(root, "", origin, mistakes);
    top.string("display", settings.display, {"auto", "kms", "surfaceless", "osmesa"});
    top.integer("rotation", settings.rotation, 0, 270, 90);
    top.integer("width", settings.width, 1, kMaxOffscreenSide);
    top.integer("height", settings.height, 1, kMaxOffscreenSide);
    top.number("fps", settings.fps, 1.0, 1000.0);
    if (const toml::table* scene = subTable(top, "scene")) {
        Reader reader(*scene, "scene.", origin, mistakes);
        const toml::node* meshNode = scene->get("mesh");
        std::string mesh;
        reader.string("mesh", mesh);
        if (meshNode && meshNode->is_string()) {
            if (!mesh.empty() && mesh != "sphere" && mesh != "torus" && mesh != "torus-knot")
                mesh = (origin.parent_path() / mesh).string();
            settings.mesh = mesh;
        }
        reader.number("rotation_speed", settings.rotationSpeed, -3600.0, 3600.0);
        reader.number("tilt", settings.camera.tiltDegrees, -90.0, 90.0);
        reader.number("fov", settings.camera.fovDegrees, 5.0, 120.0);
        std::string camera = settings.camera.orthographic ? "orthographic" : "perspective";
        reader.string("camera", camera, {"perspective", "orthographic"});
        settings.camera.orthographic = camera == "orthographic";
        reader.colour("background", settings.background);
        reader.path("assets", settings.assets);
        reader.path("mask", settings.mask);
        reader.integer("environment", settings.startEnvironment, 0, 1000);
        reader.boolean("roughness", settings.startRoughness);
        reader.rejectUnknown();
    }
    if (const toml::table* kms = subTable(top, "kms")) {
        Reader reader(*kms, "kms.", origin, mistakes);
        reader.string("card", settings.kms.card);
        reader.string("connector", settings.kms.connector);
        reader.string("mode", settings.kms.mode);
        reader.number("stats_interval", settings.kms.statsInterval, 0.0, 86400.0);
        reader.integer("samples", settings.kms.samples, 0, 16);
        // render_scale: a number, or "auto"; render_size: "WIDTHxHEIGHT".
        const toml::node* scale = kms->get("render_scale");
        std::string scaleText, sizeText;
        if (scale && scale->is_string()) reader.string("render_scale", scaleText, {"auto"});
        else reader.number("render_scale", settings.kms.renderScale.factor, 0.25, 1.0);
        settings.kms.renderScale.automatic = scaleText == "auto";
        reader.string("render_size", sizeText);
        if (!sizeText.empty()) {
            settings.kms.renderScale.size = parseRenderSize(sizeText);
            if (settings.kms.renderScale.size.x == 0)
                reader.mistake(*kms->get("render_size"), "render_size", "expected WIDTHxHEIGHT, e.g. 1920x1080, got '" + sizeText + "'");
        }
        reader.rejectUnknown();
    }
    readEnvironments(top, origin, settings, mistakes);
    readInput(top, origin, settings, mistakes);
    readSchedule(top, origin, settings, mistakes);
    if (const toml::table* control = subTable(top, "control")) {
        Reader reader(*control, "control.", origin, mistakes);
        reader.string("socket", settings.controlSocket);
        reader.rejectUnknown();
    }
    if (const toml::table* cache = subTable(top, "cache")) {
        Reader reader(*cache, "cache.", origin, mistakes);
        reader.integer("limit_mb", settings.cacheLimitMb, 0, 1 << 20);
        reader.rejectUnknown();
    }
    top.rejectUnknown();
    std::stable_sort(mistakes.begin(), mistakes.end(),
                     [](const SettingsMistake& a, const SettingsMistake& b) { return a.fileLine < b.fileLine; });
    return mistakes;
}

std::vector<ButtonConfig> InputSettings::defaultButtons()
{
    std::vector<ButtonConfig> buttons;
    for (const auto& [input, action] : {std::pair{"KEY_E", Action::NextEnvironment}, std::pair{"KEY_D", Action::ToggleRoughness},
                                        std::pair{"tty:e", Action::NextEnvironment}, std::pair{"tty:d", Action::ToggleRoughness}}) {
        ButtonConfig button;
        button.input = input;
        button.press = action;
        button.debounce = defaultDebounce(button.input);
        buttons.push_back(button);
    }
    return buttons;
}

std::vector<SettingsMistake> loadSettingsFile(const std::filesystem::path& file, Settings& settings)
{
    // O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then refuses it.
    const int fd = open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        const int error = errno;
        throw InputError(file.string() + ": cannot open settings file: " + std::strerror(error) +
                         (error == EACCES ? " (give the service's user read access)"
                                          : " (check the path given to --config)"));
    }
    struct stat status {};
    std::string text;
    const char* problem = nullptr;
    if (fstat(fd, &status) != 0 || !S_ISREG(status.st_mode))
        problem = "is not a regular file (a settings file must be a plain TOML file)";
    else if (std::uintmax_t(status.st_size) > kMaxSettingsFileBytes)
        problem = "is too large for a settings file (at most 1 MiB)";
    else {
        text.resize(std::size_t(status.st_size));
        std::size_t done = 0;
        while (done < text.size()) {  // a file that shrinks meanwhile reads short, not forever
            const ssize_t n = read(fd, text.data() + done, text.size() - done);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) break;
            done += std::size_t(n);
        }
        text.resize(done);
    }
    close(fd);
    if (problem) throw InputError(file.string() + ": " + problem);
    return loadSettingsText(text, file, settings);
}

}  // namespace spheremap
