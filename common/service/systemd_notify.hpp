#pragma once
/// The systemd readiness protocol (sd_notify(3)) without libsystemd: a service started by a
/// `Type=notify` unit tells systemd when it is active and when it is stopping, so the units'
/// ordering (exo_gait_phase After= exo_can_io ...) waits for a running loop, not for a fork.
/// Outside systemd (no NOTIFY_SOCKET) it does nothing. Not real-time safe: start-up and
/// shutdown only.

#include <string>

namespace exo::service {

/// Sends `state` (e.g. "READY=1\nSTATUS=active") to $NOTIFY_SOCKET. Returns false when the
/// variable is set but the message could not be sent (the reason in `error`); true otherwise.
bool notify_systemd(const std::string& state, std::string* error = nullptr);

}  // namespace exo::service
