// Untrusted JSON (the page's WebSocket frames, the mosaic's placement
// chunk) read with bounds: nlohmann::json's own parser keeps its nesting
// on the heap and never stops at any depth, so a 3 MB run of '[' becomes
// three million nested values, and what walks or frees them afterwards
// runs out of stack. A SAX pass that counts depth and values refuses such
// input before a tree is built; only then is the tree parsed.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <string>

namespace suelo::station {

struct JsonBounds {
    size_t max_bytes;   // the text
    size_t max_depth;   // nesting of arrays and objects (a bare number: 0)
    size_t max_values;  // every value, key and container counted
};

// False with the reason in `error` when the text is longer, deeper or has
// more values than `bounds` allow, is not strict JSON, or holds a number
// that is not finite (1e400). Never throws.
bool parse_bounded_json(const char* text, size_t len, const JsonBounds& bounds, nlohmann::json& out,
                        std::string& error);

}  // namespace suelo::station
