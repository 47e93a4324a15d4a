// The devices `suelo run` and `suelo sim` build alike from the configuration:
// the drive-command key, the three IMU chips on a bus, the telemetry socket,
// the recorder (`suelo record`, `suelo sim --record`).
// Each reports its failure once, naming the key ("suelo run: imu...").
#pragma once

#include <memory>
#include <string>

#include "dataset/recorder.h"
#include "drivers/chip_imu_source.h"
#include "drivers/imu_chips.h"
#include "firmware/config/config.h"
#include "hal/linux/udp_socket.h"
#include "protocol/mavlink.h"

namespace suelo {

// telemetry.signing_key_file into `key`. 0 with `loaded` true, 0 with it
// false when no file is configured, or a negative errno (reported, with
// `prog` as the prefix: "suelo run").
int load_drive_key(const Config& cfg, const char* prog, mavlink::SigningKey& key, bool& loaded);

// The L3GD20H gyro and the LSM303DLHC accelerometer and magnetometer at the
// configured addresses, read together as one IMU source.
struct ImuChips {
    ImuChips(hal::I2cBus& bus, hal::Clock& clock, const Config& cfg);
    drivers::L3gd20h gyro;
    drivers::Lsm303Accel accel;
    drivers::Lsm303Mag mag;
    drivers::ChipImuSource source;
};

// The telemetry socket: bound to telemetry.udp_bind, sending to
// telemetry.udp_peer; `out` stays empty when udp_peer is empty. 0, or a
// negative errno with `error` naming the key.
int open_telemetry_socket(const Config& cfg, hal::Sys& sys, std::unique_ptr<hal::UdpSocket>& out,
                          std::string& error);

// The recorder of the configured camera's frames and the IMU's samples into
// `dir`, opened (refused when `dir` is not empty); lossless waits for the
// writer instead of dropping (a simulated clock only). nullptr when it
// cannot open, reported after `what` (the option: "suelo record: --out").
std::unique_ptr<Recorder> open_recorder(const Config& cfg, const std::string& dir, bool lossless,
                                        const char* what);

}  // namespace suelo
