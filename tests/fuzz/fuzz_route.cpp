// The simulator's route files (firmware/route_follower.h, `suelo sim --route
// FILE`): lines of "x y" in metres with '#' comments, read by load_route()
// from a file, which the target writes to a scratch file.
// Checks: a loaded route has waypoints, each finite and within the 100 m
// the loader allows, and its length is finite; a refused one says why.
#include <cmath>
#include <string>

#include "firmware/robot/route_follower.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string& path = fuzz::scratch_file("route");
    fuzz::write_file(path, data, size);
    Route route;
    std::string error;
    const bool ok = load_route(path, route, error);
    if (!ok) {
        FUZZ_CHECK(!error.empty());
        return 0;
    }
    FUZZ_CHECK(!route.points.empty());
    for (const Waypoint& w : route.points)
        FUZZ_CHECK(std::isfinite(w.x) && std::isfinite(w.y) && std::fabs(w.x) <= 100 &&
                   std::fabs(w.y) <= 100);
    FUZZ_CHECK(std::isfinite(route.length()));
    return 0;
}
