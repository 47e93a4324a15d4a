// Counts the ARM instructions a guest program executed under qemu-user, by
// stage of suelo's frame path, from qemu's own log:
//   qemu-arm-static -d in_asm,nochain,exec -D LOG prog ...
// `in_asm` prints every translated block once (its guest instructions),
// `exec` a line each time a block runs, `nochain` makes qemu go through the
// logger between blocks. Summing instructions x executions gives the exact
// count (it agrees with -singlestep to the instruction).
//
//   qemu_icount LOG|- [--symbols NM_N] [--marker HEX] [--skip K] [--lib STAGE=SYMFILE]... [--top N]
//               [--per-call N --only SUBSTR [--leaf SUBSTR]]
// --per-call: instructions per call (N calls each) of the functions whose
// names hold --only, including the leaves they called; --leaf marks more
// functions as leaves (the kernels, charged to the benchmark's wrappers).
//
// --marker: the guest address of Pipeline::process_frame; each entry is a
// frame. The steady-state window runs from the K-th entry (default 3: the
// first frames take keyframes and start the filters) to the last one;
// everything before the first entry is start-up.
// --lib STAGE=FILE: symbols (one per line, from nm) that belong to a
// library; STAGE is a stage name, or `leaf` for runtime code (libc, libm,
// libgcc, libstdc++) whose cost is charged to the stage that called it.
// Host tool; reads the log as a stream, so a FIFO works.
#include <cxxabi.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace {

struct Rule {
    const char* needle;  // substring of the demangled name
    const char* stage;
    bool leaf;  // charged to the stage that called it
};

// suelo's own functions, first match wins. The kernels are leaves: SAD runs
// for the search and for the forward-backward check.
const Rule kRules[] = {
    {"MjpegDecoder", "jpeg decode", false},
    {"PngDecoder", "png decode", false},
    {"apply_gain", "vignetting", false},
    {"FlatField", "vignetting", false},
    {"downsample2", "downsample", false},
    {"select_patches", "selection", false},
    {"score_patch", "selection", false},
    {"sobel_stats", "selection", false},
    {"suelo::vo::sad", "", true},
    {"::sad_offsets", "", true},  // sad_window's passes, when not inlined
    {"check_backward", "fb check", false},
    {"track_patch", "search", false},  // and track_patch_aligned
    {"::search(", "search", false},    // track_patch's steps 1-2
    {"search_integer", "search", false},
    {"check_refined", "search", false},
    {"suelo::vo::align", "aligner (vo.aligner)", false},  // align::, align_patch
    {"lk_row", "lucas-kanade", false},
    {"lk_patch", "lucas-kanade", false},
    {"lk_gradients", "lucas-kanade", false},
    {"refine_lk", "lucas-kanade", false},
    {"::refine(", "lucas-kanade", false},
    {"comes_back", "fb check", false},
    {"brightness_step", "light step", false},
    {"suelo::vo::add_offset", "", true},
    {"suelo::vo::block_sum", "", true},
    {"estimate_motion", "motion fit", false},
    {"motion_estimator", "motion fit", false},
    {"suelo::pixel_to_floor", "motion fit", true},
    {"suelo::floor_to_pixel", "motion fit", true},
    {"suelo::undistort", "motion fit", true},  // base/camera_model
    {"suelo::distort", "motion fit", true},
    {"suelo::vo::compose", "", true},
    {"suelo::vo::inverse", "", true},
    {"predict_shift", "prediction", false},
    // The floor map (BUDGET_MAP=1): the frame loop's sample, and the map's
    // own work, in step in a replay, on its own thread on the robot.
    {"FloorSampler", "floor map sample", false},
    {"suelo::map::", "floor map (its thread)", false},
    {"MapWorker", "floor map (its thread)", false},
    {"suelo::vo::", "vo frame glue", false},
    {"suelo::fusion::", "fusion", false},
    {"Pipeline::process_frame", "pipeline glue", false},
    {"Pipeline::FrameTask", "pipeline glue", false},
    {"Pipeline::ImuTask", "imu + loops", false},
    {"Pipeline::TickTask", "imu + loops", false},
    {"Pipeline::OutputTask", "output", false},
    {"Pipeline::", "pipeline glue", false},  // process_frame's steps
    {"write_tum_line", "output", false},
    {"Telemetry", "output", false},
    {"Sink", "output", false},
    {"Scheduler", "imu + loops", false},
    {"LoopStats", "imu + loops", false},
    {"Loop", "imu + loops", false},
    {"suelo::hal::Replay", "replay file I/O", false},
    {"suelo::hal::", "replay file I/O", false},
};

struct Block {
    uint32_t insns = 0;
    int func = -1;
};

struct Func {
    std::string name;  // demangled
    int stage = 0;
    bool leaf = false;
    uint64_t self_total = 0;
    uint64_t inclusive = 0;  // self + the leaf code it called
};

class Counter {
  public:
    Counter(uint32_t marker, std::string leaf) : marker_(marker & ~1u), leaf_(std::move(leaf)) {
        stage_id("other");
        stage_id("start-up");
    }

    void add_library(const std::string& stage, const std::string& file) {
        std::ifstream in(file);
        if (!in) {
            std::fprintf(stderr, "qemu_icount: %s: cannot read\n", file.c_str());
            std::exit(2);
        }
        const int id = stage == "leaf" ? -1 : stage_id(stage);
        std::string s;
        while (std::getline(in, s))
            if (!s.empty()) lib_[s] = id;
    }

    // `nm -n --defined-only` output: resolves every block's function, also
    // the assembly routines qemu's own lookup leaves unnamed (no st_size).
    void load_symbols(const std::string& file) {
        std::ifstream in(file);
        if (!in) {
            std::fprintf(stderr, "qemu_icount: %s: cannot read\n", file.c_str());
            std::exit(2);
        }
        std::string line;
        while (std::getline(in, line)) {
            // "addr type name"; a nameless symbol has two fields only.
            char addr[32], type[8], name[1024];
            if (std::sscanf(line.c_str(), "%31s %7s %1023s", addr, type, name) != 3) continue;
            const std::string t = type;
            if (t == "t" || t == "T" || t == "W" || t == "w")
                symtab_.emplace_back(static_cast<uint32_t>(std::strtoul(addr, nullptr, 16)) & ~1u,
                                     name);
        }
        std::sort(symtab_.begin(), symtab_.end());
    }

    void line(const char* p, size_t n);
    void report(int skip, int top, long per_call, const std::string& only) const;

  private:
    int stage_id(const std::string& s) {
        for (size_t i = 0; i < stages_.size(); ++i)
            if (stages_[i] == s) return static_cast<int>(i);
        stages_.push_back(s);
        return static_cast<int>(stages_.size() - 1);
    }
    int func_id(const char* sym, size_t n);
    void executed(uint32_t pc, const char* sym, size_t n);

    uint32_t marker_;
    std::string leaf_;  // functions whose names hold this are leaves too
    int owner_func_ = -1;
    std::vector<std::pair<uint32_t, std::string>> symtab_;
    std::vector<std::string> stages_;
    std::unordered_map<std::string, int> lib_;  // symbol -> stage, -1 leaf
    std::unordered_map<std::string, int> func_by_symbol_;
    std::vector<Func> funcs_;
    std::unordered_map<uint32_t, Block> blocks_;
    // The block being disassembled (in_asm).
    bool in_block_ = false;
    uint32_t block_pc_ = 0, block_insns_ = 0;
    // Execution state.
    int owner_stage_ = 1;          // start-up until the first frame
    std::vector<uint64_t> marks_;  // total instructions at each marker entry
    uint64_t total_ = 0;
    std::vector<std::vector<uint64_t>> stage_at_mark_;  // per-stage totals at each mark
    std::vector<uint64_t> stage_total_;
    std::vector<std::vector<uint64_t>> func_at_mark_;  // per-function totals at each mark
};

int Counter::func_id(const char* sym, size_t n) {
    std::string s(sym, n);
    auto it = func_by_symbol_.find(s);
    if (it != func_by_symbol_.end()) return it->second;
    Func f;
    int status = 0;
    char* d = abi::__cxa_demangle(s.c_str(), nullptr, nullptr, &status);
    f.name = status == 0 && d ? d : (s.empty() ? "?" : s);
    std::free(d);
    auto lib = lib_.find(s);
    if (lib != lib_.end()) {
        f.leaf = lib->second < 0;
        f.stage = f.leaf ? 0 : lib->second;
    } else {
        f.stage = 0;
        for (const Rule& r : kRules) {
            if (f.name.find(r.needle) == std::string::npos) continue;
            f.leaf = r.leaf;
            f.stage = r.stage[0] ? stage_id(r.stage) : 0;
            break;
        }
    }
    if (!leaf_.empty() && f.name.find(leaf_) != std::string::npos) f.leaf = true;
    funcs_.push_back(f);
    const int id = static_cast<int>(funcs_.size() - 1);
    func_by_symbol_.emplace(std::move(s), id);
    return id;
}

void Counter::executed(uint32_t pc, const char* sym, size_t n) {
    Block& b = blocks_[pc];
    if (b.func < 0) {
        if (!symtab_.empty()) {
            auto it = std::upper_bound(symtab_.begin(), symtab_.end(),
                                       std::make_pair(pc, std::string("\x7f")));
            if (it != symtab_.begin()) {
                --it;
                sym = it->second.c_str();
                n = it->second.size();
            }
        }
        b.func = func_id(sym, n);
    }
    if (pc == marker_) {
        if (marks_.empty()) owner_stage_ = 0;
        marks_.push_back(total_);
        stage_at_mark_.push_back(stage_total_);
        std::vector<uint64_t> snap(funcs_.size());
        for (size_t i = 0; i < funcs_.size(); ++i)
            snap[i] = funcs_[i].self_total;
        func_at_mark_.push_back(std::move(snap));
    }
    Func& f = funcs_[b.func];
    int stage = owner_stage_;
    if (!f.leaf && !marks_.empty()) {
        stage = f.stage;
        owner_stage_ = f.stage;
    } else if (!f.leaf) {
        stage = 1;  // before the first frame everything is start-up
    }
    if (static_cast<size_t>(stage) >= stage_total_.size()) stage_total_.resize(stages_.size());
    stage_total_[stage] += b.insns;
    total_ += b.insns;
    f.self_total += b.insns;
    if (!f.leaf) owner_func_ = b.func;
    if (owner_func_ >= 0) funcs_[owner_func_].inclusive += b.insns;
}

void Counter::line(const char* p, size_t n) {
    if (in_block_) {
        if (n == 0) {
            blocks_[block_pc_].insns = block_insns_;
            in_block_ = false;
        } else if (n > 10 && p[0] == '0' && p[1] == 'x') {
            if (block_insns_ == 0) block_pc_ = static_cast<uint32_t>(std::strtoul(p, nullptr, 16));
            ++block_insns_;
        }
        return;
    }
    if (n >= 3 && std::memcmp(p, "IN:", 3) == 0) {
        in_block_ = true;
        block_insns_ = 0;
        return;
    }
    if (n < 8 || std::memcmp(p, "Trace ", 6) != 0) return;
    // Trace 0: 0x7f4e880000c0 [cs_base/pc/flags/cflags] symbol
    const char* lb = static_cast<const char*>(std::memchr(p, '[', n));
    if (!lb) return;
    const char* slash = static_cast<const char*>(std::memchr(lb, '/', n - (lb - p)));
    if (!slash) return;
    char* end = nullptr;
    const uint32_t pc = static_cast<uint32_t>(std::strtoul(slash + 1, &end, 16));
    const char* rb = static_cast<const char*>(std::memchr(end, ']', n - (end - p)));
    if (!rb) return;
    const char* sym = rb + 1;
    while (sym < p + n && *sym == ' ')
        ++sym;
    executed(pc, sym, static_cast<size_t>(p + n - sym));
}

void Counter::report(int skip, int top, long per_call, const std::string& only) const {
    if (per_call > 0) {
        // Kernel mode: instructions per call of each function matching `only`,
        // with the leaf code it called.
        std::vector<const Func*> v;
        for (const Func& f : funcs_)
            if (f.name.find(only) != std::string::npos && f.inclusive > 0) v.push_back(&f);
        std::sort(v.begin(), v.end(),
                  [](const Func* a, const Func* b) { return a->name < b->name; });
        for (const Func* f : v)
            std::printf("%12.0f  %s\n", static_cast<double>(f->inclusive) / per_call,
                        f->name.c_str());
        return;
    }
    const size_t first = static_cast<size_t>(skip > 0 ? skip - 1 : 0);
    std::printf("instructions  %llu in all, %zu frames\n", static_cast<unsigned long long>(total_),
                marks_.size());
    if (marks_.empty() || marks_.size() <= first + 1) {
        std::printf("too few frames for a steady-state window (need more than %zu)\n", first + 1);
        return;
    }
    const size_t last = marks_.size() - 1;
    const double frames = static_cast<double>(last - first);
    std::printf("start-up      %.1f M (before the first frame)\n", marks_[0] / 1e6);
    std::printf("window        frames %zu..%zu of %zu\n", first + 1, last + 1, marks_.size());
    std::printf("per frame     %.3f M instructions (the whole frame loop)\n",
                static_cast<double>(marks_[last] - marks_[first]) / frames / 1e6);
    std::vector<std::pair<double, std::string>> rows;
    for (size_t s = 0; s < stages_.size(); ++s) {
        const uint64_t a = s < stage_at_mark_[first].size() ? stage_at_mark_[first][s] : 0;
        const uint64_t b = s < stage_at_mark_[last].size() ? stage_at_mark_[last][s] : 0;
        if (b > a) rows.emplace_back(static_cast<double>(b - a) / frames, stages_[s]);
    }
    std::sort(rows.rbegin(), rows.rend());
    for (const auto& r : rows)
        std::printf("  stage %-18s %9.3f M/frame\n", r.second.c_str(), r.first / 1e6);
    if (top <= 0) return;
    const std::vector<uint64_t>& a = func_at_mark_[first];
    const std::vector<uint64_t>& b = func_at_mark_[last];
    std::vector<std::pair<uint64_t, size_t>> v;
    for (size_t i = 0; i < b.size(); ++i) {
        const uint64_t d = b[i] - (i < a.size() ? a[i] : 0);
        if (d > 0) v.emplace_back(d, i);
    }
    std::sort(v.rbegin(), v.rend());
    std::printf("top functions in the window (self instructions per frame, k):\n");
    for (int i = 0; i < top && i < static_cast<int>(v.size()); ++i) {
        const Func& f = funcs_[v[i].second];
        std::printf("  %9.1f  %-16s %.90s\n", v[i].first / frames / 1e3,
                    f.leaf ? "(leaf)" : stages_[f.stage].c_str(), f.name.c_str());
    }
}

int usage() {
    std::fprintf(stderr,
                 "usage: qemu_icount LOG|- [--symbols NM_N] [--marker HEX] [--skip K] [--lib "
                 "STAGE=SYMFILE]... "
                 "[--top N] [--per-call N --only SUBSTR [--leaf SUBSTR]]\n");
    return 2;
}

struct Args {
    const char* path = nullptr;
    uint32_t marker = 0xffffffffu;
    int skip = 3, top = 25;
    long per_call = 0;
    std::string only, symbols, leaf;
    std::vector<std::pair<std::string, std::string>> libs;
};

// The command line into `args`; false when it is not one.
bool parse_args(int argc, char** argv, Args& args) {
    if (argc < 2) return false;
    args.path = argv[1];
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (i + 1 >= argc) return false;
        const char* v = argv[++i];
        if (a == "--marker")
            args.marker = static_cast<uint32_t>(std::strtoul(v, nullptr, 16));
        else if (a == "--skip")
            args.skip = std::atoi(v);
        else if (a == "--top")
            args.top = std::atoi(v);
        else if (a == "--per-call")
            args.per_call = std::atol(v);
        else if (a == "--leaf")
            args.leaf = v;
        else if (a == "--symbols")
            args.symbols = v;
        else if (a == "--only")
            args.only = v;
        else if (a == "--lib") {
            const char* eq = std::strchr(v, '=');
            if (!eq) return false;
            args.libs.emplace_back(std::string(v, eq), std::string(eq + 1));
        } else
            return false;
    }
    return true;
}

// Every line of the log on fd into the counter, read in 4 MiB blocks.
// False (printed) on a read error.
bool count_lines(int fd, Counter& c) {
    std::vector<char> buf(1 << 22);
    size_t have = 0;
    for (;;) {
        const ssize_t r = read(fd, buf.data() + have, buf.size() - have);
        if (r < 0) {
            std::perror("read");
            return false;
        }
        if (r == 0) return true;
        have += static_cast<size_t>(r);
        size_t start = 0;
        for (;;) {
            const char* nl =
                static_cast<const char*>(std::memchr(buf.data() + start, '\n', have - start));
            if (!nl) break;
            c.line(buf.data() + start, static_cast<size_t>(nl - (buf.data() + start)));
            start = static_cast<size_t>(nl - buf.data()) + 1;
        }
        std::memmove(buf.data(), buf.data() + start, have - start);
        have -= start;
    }
}

}  // namespace

int main(int argc, char** argv) {
    Args args;
    if (!parse_args(argc, argv, args)) return usage();
    Counter c(args.marker, args.leaf);
    if (!args.symbols.empty()) c.load_symbols(args.symbols);
    for (const auto& l : args.libs)
        c.add_library(l.first, l.second);
    const int fd = std::strcmp(args.path, "-") == 0 ? 0 : open(args.path, O_RDONLY);
    if (fd < 0) {
        std::perror(args.path);
        return 2;
    }
    if (!count_lines(fd, c)) return 2;
    c.report(args.skip, args.top, args.per_call, args.only);
    return 0;
}
