#pragma once
// Flattening of decoded messages (JSON) into named scalar columns for CSV export and plots:
// {"header": {"seq": 3}, "q": [0.1, 0.2]} -> header.seq = 3, q[0] = 0.1, q[1] = 0.2.
#include <string>
#include <utility>
#include <vector>

namespace alma::recorder {

/// (column, value text) pairs of a JSON document, in document order; strings keep their JSON quoting removed.
/// Throws std::invalid_argument when `json` does not parse.
std::vector<std::pair<std::string, std::string>> FlattenJson(const std::string& json);

/// CSV field quoting (RFC 4180): quotes a field holding a comma, quote or newline.
std::string CsvField(const std::string& text);

}  // namespace alma::recorder
