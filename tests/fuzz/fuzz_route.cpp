// The simulator's route files (firmware/route_follower.h, `suelo sim --route
// FILE`): lines of "x y" in metres with '#' comments, read by load_route()
// from a file, which the target writes to a private temp file.
// Checks: a loaded route has waypoints, each finite and within the 100 m
// the loader allows, and its length is finite; a refused one says why.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "firmware/route_follower.h"
#include "tests/fuzz/fuzz_support.h"

using namespace suelo;

namespace {

std::string g_path;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    char tmpl[] = "/dev/shm/suelo-fuzz-route-XXXXXX";  // tmpfs: no disk per input
    const int fd = mkstemp(tmpl);
    FUZZ_CHECK(fd >= 0);
    ::close(fd);
    g_path = tmpl;
    std::atexit([] { ::unlink(g_path.c_str()); });
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    FILE* f = std::fopen(g_path.c_str(), "wb");
    FUZZ_CHECK(f != nullptr);
    FUZZ_CHECK(std::fwrite(data, 1, size, f) == size);
    std::fclose(f);
    Route route;
    std::string error;
    const bool ok = load_route(g_path, route, error);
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
