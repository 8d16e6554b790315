#include "settings.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <variant>

#include <fcntl.h>
#include <sys/stat.h>
#include <toml++/toml.h>
#include <unistd.h>

#include "image.hpp"
#include "render_scale.hpp"
#include "settings_schema.hpp"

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

// Walks one table, checking each key against its row in the schema (settings_schema.hpp);
// remembers which keys it has asked about, so that a key in the schema that no code reads
// is found by the first test that reads its table.
// A mistake is recorded and the key keeps the value it had (its default); reading goes on.
class Reader {
public:
    // `section`: the schema's name for the table ("scene", "buttons"; "" at the top);
    // `prefix`: the key's prefix in messages ("scene.", "buttons[2].").
    Reader(const toml::table& table, std::string section, std::string prefix, const std::filesystem::path& origin,
           std::vector<SettingsMistake>& mistakes)
        : table_(table), section_(std::move(section)), prefix_(std::move(prefix)), origin_(origin), mistakes_(mistakes) {}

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
        asked_.push_back(key);
        return table_.get(key);
    }

    // Every key of this table that the schema gives a field in Settings.
    void fields(Settings& settings)
    {
        for (const SettingKey& row : settingKeys()) {
            if (row.section() != section_) continue;
            std::visit(
                [&](auto field) {
                    if constexpr (!std::is_same_v<decltype(field), std::monostate>) read(std::string(row.name()), field(settings));
                },
                row.field);
        }
    }

    void number(const std::string& key, double& out)
    {
        const SettingKey& row = schemaRow(key);
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_number()) return mistake(*node, key, "expected a number, got " + typeName(*node));
        const double value = node->value<double>().value_or(0.0);
        if (const auto expected = outOfRange(row, value)) return mistake(*node, key, *expected + ", got " + formatNumber(value));
        out = value;
    }
    void number(const std::string& key, float& out)
    {
        double value = out;
        number(key, value);
        out = float(value);
    }
    void integer(const std::string& key, int& out)
    {
        const SettingKey& row = schemaRow(key);
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_integer()) return mistake(*node, key, "expected an integer, got " + typeName(*node));
        const auto value = node->value<std::int64_t>().value_or(0);
        if (const auto expected = outOfRange(row, double(value)))
            return mistake(*node, key, *expected + ", got " + std::to_string(value));
        out = int(value);
    }
    void boolean(const std::string& key, bool& out)
    {
        schemaRow(key);  // only keys the schema has: a std::logic_error for any other
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_boolean()) return mistake(*node, key, "expected true or false, got " + typeName(*node));
        out = node->value<bool>().value_or(false);
    }
    // A key with words takes only those, unless it is a path (scene.mesh: a built-in
    // shape's name, or a file).
    void string(const std::string& key, std::string& out)
    {
        const SettingKey& row = schemaRow(key);
        const toml::node* node = find(key);
        if (!node) return;
        if (!node->is_string()) return mistake(*node, key, "expected a string, got " + typeName(*node));
        const std::string value = node->value<std::string>().value_or("");
        const auto words = row.wordList();
        if (row.kind != SettingKind::Path && !words.empty() && std::find(words.begin(), words.end(), value) == words.end()) {
            std::string list;
            for (const std::string_view word : words) list += (list.empty() ? "" : ", ") + std::string(word);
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
        const std::string range = rangeText(schemaRow(key));
        const toml::node* node = find(key);
        if (!node) return;
        const toml::array* array = node->as_array();
        if (!array || array->size() != 3 || !allNumbers(*array))
            return mistake(*node, key, "expected [red, green, blue] with numbers from " + range);
        glm::vec3 colour;
        for (int i = 0; i < 3; ++i) {
            const double c = (*array)[std::size_t(i)].value<double>().value_or(-1.0);
            if (outOfRange(schemaRow(key), c)) return mistake(*node, key, "expected colour values from " + range);
            colour[i] = float(c);
        }
        out = colour;
    }
    void strings(const std::string& key, std::vector<std::string>& out)
    {
        schemaRow(key);  // only keys the schema has
        const toml::node* node = find(key);
        if (!node) return;
        const toml::array* array = node->as_array();
        if (!array || (!array->empty() && !array->is_homogeneous(toml::node_type::string)))
            return mistake(*node, key, "expected an array of strings");
        out.clear();
        for (const auto& e : *array) out.push_back(e.value<std::string>().value_or(""));
    }

    // Every key not in the schema's table is a mistake (a typo most likely): say so, with
    // the known ones, and ignore it.
    void rejectUnknown()
    {
        std::vector<std::string> known;
        for (const SettingKey& row : settingKeys())
            if (row.section() == section_) known.emplace_back(row.name());
        if (section_.empty())
            for (const std::string_view section : settingSections()) known.emplace_back(section);
        for (const std::string& key : known)
            if (std::find(asked_.begin(), asked_.end(), key) == asked_.end())
                throw std::logic_error("settings schema: " + prefix_ + key + " is never read (read it in app/settings/settings.cpp)");
        const int before = valueMistakes_;
        for (const auto& [key, node] : table_) {
            const std::string name(key.str());
            if (std::find(known.begin(), known.end(), name) != known.end()) continue;
            std::string list;
            for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
            mistake(node, name, "unknown key (known here: " + list + ")", "ignored");
        }
        valueMistakes_ = before;
    }

private:
    const SettingKey& schemaRow(const std::string& key) const
    {
        return settingKey(section_.empty() ? key : section_ + "." + key);
    }
    void read(const std::string& key, double& out) { number(key, out); }
    void read(const std::string& key, float& out) { number(key, out); }
    void read(const std::string& key, int& out) { integer(key, out); }
    void read(const std::string& key, bool& out) { boolean(key, out); }
    void read(const std::string& key, std::string& out) { string(key, out); }
    void read(const std::string& key, std::filesystem::path& out) { path(key, out); }
    void read(const std::string& key, glm::vec3& out) { colour(key, out); }
    void read(const std::string& key, std::vector<std::string>& out) { strings(key, out); }

    static bool allNumbers(const toml::array& array)
    {
        for (const auto& e : array)
            if (!e.is_number()) return false;
        return true;
    }

    const toml::table& table_;
    std::string section_;
    std::string prefix_;
    const std::filesystem::path& origin_;
    std::vector<SettingsMistake>& mistakes_;
    std::vector<std::string> asked_;
    int valueMistakes_ = 0;
};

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
        Reader reader(table, "buttons", "buttons[" + std::to_string(i) + "].", origin, mistakes);
        constexpr const char* kLeftOut = "that button is left out";
        ButtonConfig button;
        std::string press, hold;
        reader.string("input", button.input);
        reader.string("press", press);
        reader.string("hold", hold);
        button.debounce = defaultDebounce(button.input);
        reader.number("debounce", button.debounce);
        reader.number("hold_time", button.holdTime);
        reader.number("repeat", button.repeat);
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
    if (const toml::table* table = subTable(top, "input")) {
        Reader reader(*table, "input", "input.", origin, mistakes);
        reader.fields(settings);
        reader.rejectUnknown();
    }
    if (const toml::table* table = subTable(top, "evdev")) {
        Reader reader(*table, "evdev", "evdev.", origin, mistakes);
        reader.fields(settings);
        reader.rejectUnknown();
    }
    if (const toml::table* table = subTable(top, "gpio")) {
        Reader reader(*table, "gpio", "gpio.", origin, mistakes);
        reader.fields(settings);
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
        reader.string("exposure", automatic);
    } else {
        double ev = std::nan("");
        reader.number("exposure", ev);
        if (!std::isnan(ev)) source.exposure = float(ev);
    }
    reader.number("yaw", source.yaw);
    reader.number("pitch", source.pitch);
    reader.number("roughness", source.roughness);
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
        Reader reader(table, "environments", "environments[" + std::to_string(i) + "].", origin, mistakes);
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
    Reader reader(*table, "schedule", "schedule.", origin, mistakes);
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
    reader.fields(settings);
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
    Reader top(root, "", "", origin, mistakes);
    top.fields(settings);
    if (const toml::table* scene = subTable(top, "scene")) {
        Reader reader(*scene, "scene", "scene.", origin, mistakes);
        reader.fields(settings);
        const toml::node* meshNode = scene->get("mesh");
        std::string mesh;
        reader.string("mesh", mesh);
        if (meshNode && meshNode->is_string()) {
            const auto shapes = settingKey("scene.mesh").wordList();  // a built-in shape's name is not a path
            if (!mesh.empty() && std::find(shapes.begin(), shapes.end(), mesh) == shapes.end())
                mesh = (origin.parent_path() / mesh).string();
            settings.mesh = mesh;
        }
        std::string camera = settings.camera.orthographic ? "orthographic" : "perspective";
        reader.string("camera", camera);
        settings.camera.orthographic = camera == "orthographic";
        reader.rejectUnknown();
    }
    if (const toml::table* kms = subTable(top, "kms")) {
        Reader reader(*kms, "kms", "kms.", origin, mistakes);
        reader.fields(settings);
        // render_scale: a number, or "auto"; render_size: "WIDTHxHEIGHT".
        const toml::node* scale = kms->get("render_scale");
        std::string scaleText, sizeText;
        if (scale && scale->is_string()) reader.string("render_scale", scaleText);
        else reader.number("render_scale", settings.kms.renderScale.factor);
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
        Reader reader(*control, "control", "control.", origin, mistakes);
        reader.fields(settings);
        reader.rejectUnknown();
    }
    if (const toml::table* cache = subTable(top, "cache")) {
        Reader reader(*cache, "cache", "cache.", origin, mistakes);
        reader.fields(settings);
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
