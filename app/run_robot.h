// `suelo run`: the firmware on the robot. Builds every device from the
// configuration with the Linux backends (V4L2 camera behind the watchdog,
// the ST chips on i2c-dev, L298N on libgpiod + sysfs or software PWM, UDP
// and serial telemetry), runs the Robot's loops on real-time threads until
// SIGINT/SIGTERM, and stops the motors on the way out, whatever the reason.
#pragma once

#include "app/map_runner.h"

#include "firmware/config/config.h"

namespace suelo {

struct RunOptions {
    const char* trajectory = nullptr;  // also write every pose to this TUM file
    double duration_s = 0.0;           // stop after this long (0: until a signal)
    const char* record = nullptr;      // suelo record: also record the sensors here
    MapOptions map;                    // --map / --map-out (the map thread)
};

// Returns the process exit code; every failure is explained on stderr.
int run_robot(const Config& cfg, const RunOptions& opt);

// `suelo motors-off`: drives the L298N inputs low and the PWM duty to 0.
// GPIO lines and sysfs PWM keep their state when a process dies, so the
// systemd unit runs this after the firmware exits, whatever killed it.
int motors_off(const Config& cfg);

}  // namespace suelo
