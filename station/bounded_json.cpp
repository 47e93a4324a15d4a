#include "station/bounded_json.h"

#include <cmath>
#include <new>

namespace suelo::station {
namespace {

using json = nlohmann::json;

// Counts and stops: returning false from a SAX event ends sax_parse() at
// once, so no more of the text is read than the bounds allow.
class BoundsCheck final : public nlohmann::json_sax<json> {
  public:
    explicit BoundsCheck(const JsonBounds& b) : bounds_(b) {}
    const std::string& error() const { return error_; }

    bool null() override { return value(); }
    bool boolean(bool) override { return value(); }
    bool number_integer(number_integer_t) override { return value(); }
    bool number_unsigned(number_unsigned_t) override { return value(); }
    bool number_float(number_float_t v, const string_t&) override {
        if (!std::isfinite(v)) return fail("a number out of range");
        return value();
    }
    bool string(string_t&) override { return value(); }
    bool binary(binary_t&) override { return value(); }
    bool key(string_t&) override { return value(); }
    bool start_object(std::size_t) override { return open(); }
    bool end_object() override { return close(); }
    bool start_array(std::size_t) override { return open(); }
    bool end_array() override { return close(); }
    bool parse_error(std::size_t, const std::string&,
                     const nlohmann::detail::exception& e) override {
        // "[json.exception.parse_error.101] parse error at ...": the part after the tag.
        const std::string what = e.what();
        const size_t tag = what.find("] ");
        return fail(tag == std::string::npos ? what : what.substr(tag + 2));
    }

  private:
    bool fail(const std::string& why) {
        error_ = why;
        return false;
    }
    bool value() {
        if (++values_ > bounds_.max_values)
            return fail("more than " + std::to_string(bounds_.max_values) + " values");
        return true;
    }
    bool open() {
        if (++depth_ > bounds_.max_depth)
            return fail("nested deeper than " + std::to_string(bounds_.max_depth));
        return value();
    }
    bool close() {
        --depth_;
        return true;
    }

    const JsonBounds& bounds_;
    size_t depth_ = 0, values_ = 0;
    std::string error_;
};

}  // namespace

bool parse_bounded_json(const char* text, size_t len, const JsonBounds& bounds, json& out,
                        std::string& error) {
    if (len > bounds.max_bytes) {
        error = std::to_string(len) + " bytes, more than " + std::to_string(bounds.max_bytes);
        return false;
    }
    // The checks above are the validation; this catch is for what no input
    // check can rule out (std::bad_alloc), so nothing escapes to a caller
    // that is a C callback.
    try {
        BoundsCheck check(bounds);
        if (!json::sax_parse(text, text + len, &check)) {
            error = check.error().empty() ? "not JSON" : check.error();
            return false;
        }
        out = json::parse(text, text + len, nullptr, false);
        if (out.is_discarded()) {
            error = "not JSON";
            return false;
        }
        return true;
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
}

}  // namespace suelo::station
