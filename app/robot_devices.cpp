#include "app/robot_devices.h"

#include <cstdio>
#include <cstring>

#include "firmware/config/camera_config.h"
#include "protocol/signing_key.h"

namespace suelo {

int load_drive_key(const Config& cfg, const char* prog, mavlink::SigningKey& key, bool& loaded) {
    loaded = false;
    if (cfg.telemetry.signing_key_file.empty()) return 0;
    std::string error;
    if (const int r = load_signing_key(cfg.telemetry.signing_key_file, key, error); r < 0) {
        std::fprintf(stderr, "%s: telemetry.signing_key_file: %s\n", prog, error.c_str());
        return r;
    }
    loaded = true;
    return 0;
}

ImuChips::ImuChips(hal::I2cBus& bus, hal::Clock& clock, const Config& cfg)
    : gyro(bus, clock, static_cast<uint8_t>(cfg.imu.gyro_address)),
      accel(bus, clock, static_cast<uint8_t>(cfg.imu.accel_address)),
      mag(bus, clock, static_cast<uint8_t>(cfg.imu.mag_address)),
      source(gyro, accel, mag, clock) {}

int open_telemetry_socket(const Config& cfg, hal::Sys& sys, std::unique_ptr<hal::UdpSocket>& out,
                          std::string& error) {
    out.reset();
    const std::string& bind_text = cfg.telemetry.udp_bind;
    if (cfg.telemetry.udp_peer.empty()) return 0;
    hal::Endpoint local{}, peer{};
    if (const int r = telemetry_endpoints(cfg, local, peer, error); r < 0) return r;
    auto udp = std::make_unique<hal::UdpSocket>(sys);
    if (const int r = udp->open(local, peer); r < 0) {
        error = "telemetry.udp_bind " + bind_text + ": " + std::strerror(-r);
        return r;
    }
    out = std::move(udp);
    return 0;
}

std::unique_ptr<Recorder> open_recorder(const Config& cfg, const std::string& dir, bool lossless,
                                        const char* what) {
    RecorderParams rec;
    rec.dir = dir;
    rec.width = cfg.camera.width;
    rec.height = cfg.camera.height;
    rec.fps = cfg.camera.fps;
    rec.camera = camera_from_config(cfg);
    rec.lossless = lossless;
    auto recorder = std::make_unique<Recorder>(rec);
    std::string error;
    if (recorder->open(error) < 0) {
        std::fprintf(stderr, "%s %s\n", what, error.c_str());
        return nullptr;
    }
    return recorder;
}

}  // namespace suelo
