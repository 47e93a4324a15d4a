#include "fusion/angle_history.h"

namespace suelo::fusion {

bool AngleHistory::push(TimeNs t, const BodyAngles& a) {
    if (count_ > 0 && t <= back(0).t) return false;
    if (count_ >= 2 && back(0).t - back(1).t < kMinSpacing) {  // the newest was provisional
        hist_[(head_ + kEntries - 1) % kEntries] = Entry{t, a};
        return true;
    }
    hist_[head_] = Entry{t, a};
    head_ = (head_ + 1) % kEntries;
    if (count_ < kEntries) ++count_;
    return true;
}

TimeNs AngleHistory::newest_time() const {
    return count_ > 0 ? back(0).t : 0;
}

bool AngleHistory::at(TimeNs t, BodyAngles& out) const {
    if (count_ == 0) return false;
    const Entry& oldest = back(count_ - 1);
    if (t <= oldest.t) {
        out = oldest.a;
        return true;
    }
    if (t >= back(0).t) {
        out = back(0).a;
        return true;
    }
    // Newest first: frames ask about the recent past.
    for (int k = 1; k < count_; ++k) {
        const Entry& a = back(k);
        const Entry& b = back(k - 1);
        if (t >= a.t) {
            const double f = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
            out.x = a.a.x + f * (b.a.x - a.a.x);
            out.y = a.a.y + f * (b.a.y - a.a.y);
            out.z = a.a.z + f * (b.a.z - a.a.z);
            return true;
        }
    }
    out = oldest.a;
    return true;
}

}  // namespace suelo::fusion
