// The log: one line per event on stderr, with a priority. Under systemd, when stderr is
// the journal's stream ($JOURNAL_STREAM names its device and inode), each line starts
// with the kernel-style "<N>" prefix of sd-daemon.h (SD_ERR, SD_WARNING, SD_NOTICE,
// SD_INFO), which journald turns into the entry's priority (journalctl -p warning), and
// the program name is left out (the journal has it). Anywhere else a line reads
// "spheremap: ...", as a person at a terminal expects. Output a command is asked for
// (rendered paths, probe, check) is not a log: it goes to stdout.
#pragma once

#include <string>
#include <string_view>

#include "errors.hpp"

namespace spheremap {

enum class Priority {
    Error = 3,    // the command fails
    Warning = 4,  // something fell back to a built-in: a bad file, a missing device
    Notice = 5,   // a person's doing: a button, a reload, a setting that needs a restart
    Info = 6,     // what the kiosk found and does: card, mode, first frame, pacing
};

// True when stderr is the stream $JOURNAL_STREAM ("DEVICE:INODE") names.
bool stderrIsJournal();

// The line as it is written: "<4>text\n" for the journal, "spheremap: text\n" otherwise.
// Line breaks inside `text` become spaces: one event, one line.
std::string formatLogLine(Priority priority, std::string_view text, bool journal);

// Writes one line to stderr in one write(2) (lines from other processes do not cut in).
void log(Priority priority, std::string_view text);

inline void logError(std::string_view text) { log(Priority::Error, text); }
inline void logWarning(std::string_view text) { log(Priority::Warning, text); }
inline void logNotice(std::string_view text) { log(Priority::Notice, text); }
inline void logInfo(std::string_view text) { log(Priority::Info, text); }

// A Warn that logs at `priority` (the settings, the displays and the inputs report through a Warn).
Warn logAt(Priority priority);

}  // namespace spheremap
