// The station's WebSocket frames from the page (station/page_message.h):
// what any web page could send once connected, into parse_page_message(),
// and an accepted command into the DriveControl that decides what goes to
// the robot.
// Checks: nothing throws (the frame arrives in a libwebsockets callback);
// a refusal says why; an accepted frame is a JSON object whose "type" is
// "drive" or "stop", a drive's axes finite within [-1, 1]; what is then
// sent as MANUAL_CONTROL is within -1000..1000, and nothing is sent for a
// session that is no page.
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

#include "station/drive_control.h"
#include "station/page_message.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

void check_accepted(const char* text, size_t size, const station::PageCommand& c) {
    const nlohmann::json j = nlohmann::json::parse(text, text + size, nullptr, false);
    FUZZ_CHECK(j.is_object() && j.contains("type") && j["type"].is_string());
    const bool drive = c.kind == station::PageCommand::Kind::kDrive;
    FUZZ_CHECK(j["type"].get<std::string>() == (drive ? "drive" : "stop"));
    if (!drive) return;
    FUZZ_CHECK(std::isfinite(c.x) && std::fabs(c.x) <= 1 && std::isfinite(c.r) &&
               std::fabs(c.r) <= 1);
    FUZZ_CHECK(j["x"].get<double>() == c.x && j["r"].get<double>() == c.r);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const char* text = reinterpret_cast<const char*>(data);
    station::PageCommand c;
    std::string why;
    if (!station::parse_page_message(text, size, c, why)) {
        FUZZ_CHECK(!why.empty());
        return 0;
    }
    FUZZ_CHECK(why.empty());
    check_accepted(text, size, c);
    station::DriveControl drive;
    int16_t x = 0, r = 0;
    FUZZ_CHECK(!drive.command(2, c, 1000000000) && !drive.due(1000000000, x, r));
    drive.opened(1);
    FUZZ_CHECK(drive.command(1, c, 1000000000));
    if (drive.due(1000000000, x, r)) FUZZ_CHECK(std::abs(x) <= 1000 && std::abs(r) <= 1000);
    return 0;
}
