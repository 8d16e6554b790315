// `spheremap ctl`: the control socket's client, and where the socket is.
#pragma once

#include <string>
#include <vector>

namespace spheremap {

// Where the unit's socket is (RuntimeDirectory=spheremap), and so where ctl looks first.
inline constexpr const char* kDefaultControlSocket = "/run/spheremap/control";

// The socket `run` listens on for the [control] socket setting: the setting itself when
// it is a path, $RUNTIME_DIRECTORY/control for "" under systemd, none ("") for "none"
// or "" by hand (a person running it in a terminal has the keyboard).
std::string controlSocketPath(const std::string& setting);

// Sends one command line, prints the reply: what follows "ok " on stdout (status: the
// JSON), an error on stderr (one log line). Returns 0 on ok, 1 on an error reply or no
// show to talk to, 2 for a command the protocol does not know or a path that cannot be a
// socket's (checked here first, nothing is sent).
int runControlClient(const std::string& socketPath, const std::vector<std::string>& words);

}  // namespace spheremap
