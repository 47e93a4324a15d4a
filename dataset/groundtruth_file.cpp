#include "dataset/groundtruth_file.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "base/durable_file.h"
#include "base/rotation.h"

namespace suelo::hal {

int write_groundtruth(const std::string& root, const std::vector<GroundTruthPose>& poses,
                      std::string& error) {
    const std::string dir = root + "/mav0/state_groundtruth_estimate0", path = dir + "/data.csv";
    if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
        const int e = errno;
        error = dir + ": " + std::strerror(e);
        return -e;
    }
    DurableFile out;  // base/durable_file.h: whole or not at all
    if (!out.open(path, error)) return -EIO;
    FILE* f = out.stream();
    std::fprintf(f,
                 "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
                 "q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], "
                 "b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
                 "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n");
    for (const GroundTruthPose& p : poses) {
        const Quaternion q = quaternion_from_yaw(p.yaw);
        std::fprintf(f, "%lld,%.9f,%.9f,%.9f,%.9f,0,0,%.9f,0,0,0,0,0,0,0,0,0\n",
                     static_cast<long long>(p.t), p.x, p.y, p.z, q.w, q.z);
    }
    return out.commit(error) ? 0 : -EIO;
}

}  // namespace suelo::hal
