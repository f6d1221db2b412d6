#pragma once
/// \file
/// A small, strict JSON (RFC 8259) parser for lcec's calibration readers (internal to
/// lcec/io).
///
/// Strict means: no comments, no trailing commas, no single quotes, no NaN/Infinity, no
/// leading zeros or '+' in numbers, no raw control characters in strings, valid UTF-8 and
/// paired surrogates in `\uXXXX` escapes, no duplicate keys in an object, nothing after the
/// top-level value (one leading UTF-8 byte-order mark is skipped). Nesting deeper than a
/// limit (default kJsonMaxDepth) is rejected, so hostile input cannot overflow the stack.
///
/// Every error is a FormatError "<source>:<line>:<column>: ..." (line and column 1-based,
/// the column counted in bytes). Reading a document goes through `JsonRef`, whose typed
/// accessors fail the same way and also name the value's path (`param.cam_K.data[1]`).

#include <Eigen/Core>
#include <cctype>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <locale>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_set>
#include <utility>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/io/detail/file.hpp"

namespace lcec::detail {

/// Base-10 exponent of the leading significant digit of a decimal number in `text`
/// ("123.4" -> 2, "0.05e3" -> 1); a very negative value for zero. Used to tell an
/// underflow (a tiny number: read as 0) from an overflow (an error).
inline long long decimal_magnitude(std::string_view text) noexcept {
  std::size_t i = 0;
  if (i < text.size() && (text[i] == '-' || text[i] == '+')) ++i;
  long long position = 0;  // exponent of the digit at i, relative to the first digit
  long long first_nonzero = std::numeric_limits<long long>::min();
  long long integer_digits = 0;
  bool in_fraction = false;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '.') {
      in_fraction = true;
      continue;
    }
    if (c < '0' || c > '9') break;
    if (!in_fraction) ++integer_digits;
    if (c != '0' && first_nonzero == std::numeric_limits<long long>::min()) first_nonzero = position;
    ++position;
  }
  if (first_nonzero == std::numeric_limits<long long>::min()) return std::numeric_limits<long long>::min() / 2;
  long long exponent = 0;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    bool negative = false;
    if (i < text.size() && (text[i] == '-' || text[i] == '+')) negative = text[i++] == '-';
    for (; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i) {
      if (exponent < 1000000000LL) exponent = exponent * 10 + (text[i] - '0');
    }
    if (negative) exponent = -exponent;
  }
  return integer_digits - 1 - first_nonzero + exponent;
}

/// Parses all of `text` as a decimal floating-point number, independently of the global
/// locale. Also accepts "nan", "inf" and "infinity" (any case, optional '-'); callers with
/// a stricter grammar check it first. A magnitude below the smallest double reads as a
/// signed zero. Returns false when `text` is not entirely a number or overflows a double.
inline bool parse_double(std::string_view text, double& value) {
  if (text.empty()) return false;
  const bool negative = text.front() == '-';
#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L
  const char* last = text.data() + text.size();
  const std::from_chars_result result = std::from_chars(text.data(), last, value);
  if (result.ptr != last) return false;
  if (result.ec == std::errc::result_out_of_range) {
    if (decimal_magnitude(text) >= 0) return false;  // overflow
    value = negative ? -0.0 : 0.0;
    return true;
  }
  return result.ec == std::errc();
#else
  // No floating-point from_chars in this standard library: a stream in the classic locale.
  std::string lower(text.substr(negative ? 1 : 0));
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "nan") {
    value = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (lower == "inf" || lower == "infinity") {
    value = negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    return true;
  }
  if (text.front() == '+' || text.front() == ' ') return false;
  std::istringstream in{std::string(text)};
  in.imbue(std::locale::classic());
  in >> value;
  if (!in || in.peek() != std::char_traits<char>::eof()) {
    if (decimal_magnitude(text) < 0 && text.find_first_not_of("+-0123456789.eE") == std::string_view::npos) {
      value = negative ? -0.0 : 0.0;
      return true;
    }
    return false;
  }
  return true;
#endif
}

/// Default nesting limit of parse_json(): far deeper than any calibration file, far
/// shallower than what would exhaust the stack.
inline constexpr int kJsonMaxDepth = 256;

/// One parsed JSON value. Object members keep the order of the file.
class JsonValue {
 public:
  enum class Type { null, boolean, number, string, array, object };
  using Member = std::pair<std::string, JsonValue>;

  Type type() const noexcept { return type_; }
  bool is_null() const noexcept { return type_ == Type::null; }
  bool is_boolean() const noexcept { return type_ == Type::boolean; }
  bool is_number() const noexcept { return type_ == Type::number; }
  bool is_string() const noexcept { return type_ == Type::string; }
  bool is_array() const noexcept { return type_ == Type::array; }
  bool is_object() const noexcept { return type_ == Type::object; }

  /// Typed access; each throws FormatError (with the value's line and column) when the
  /// value has another type. Prefer JsonRef, whose messages also name the file and path.
  bool as_boolean() const {
    expect(Type::boolean);
    return boolean_;
  }
  double as_number() const {
    expect(Type::number);
    return number_;
  }
  const std::string& as_string() const {
    expect(Type::string);
    return string_;
  }
  const std::vector<JsonValue>& as_array() const {
    expect(Type::array);
    return elements_;
  }
  const std::vector<Member>& as_object() const {
    expect(Type::object);
    return members_;
  }

  /// The member named `key`, or nullptr when absent or when this is not an object.
  const JsonValue* find(std::string_view key) const noexcept {
    if (type_ != Type::object) return nullptr;
    for (const Member& member : members_) {
      if (member.first == key) return &member.second;
    }
    return nullptr;
  }

  /// Where the value starts in the text (1-based; column in bytes).
  int line() const noexcept { return line_; }
  int column() const noexcept { return column_; }

  static const char* type_name(Type type) noexcept {
    switch (type) {
      case Type::null:
        return "null";
      case Type::boolean:
        return "a boolean";
      case Type::number:
        return "a number";
      case Type::string:
        return "a string";
      case Type::array:
        return "an array";
      case Type::object:
        return "an object";
    }
    return "?";
  }

 private:
  friend class JsonParser;

  void expect(Type wanted) const {
    if (type_ != wanted) {
      throw FormatError("JSON value at line " + std::to_string(line_) + ", column " + std::to_string(column_) + " is " +
                        type_name(type_) + ", expected " + type_name(wanted));
    }
  }

  Type type_ = Type::null;
  bool boolean_ = false;
  double number_ = 0;
  std::string string_;
  std::vector<JsonValue> elements_;
  std::vector<Member> members_;
  int line_ = 1;
  int column_ = 1;
};

/// Recursive-descent parser behind parse_json(). Line breaks are only legal between
/// tokens, so the current line is tracked while skipping whitespace.
class JsonParser {
 public:
  JsonParser(std::string_view text, const std::string& source, int max_depth) : text_(text), source_(source), max_depth_(max_depth) {}

  JsonValue parse_document() {
    pos_ = utf8_bom_length(text_);
    JsonValue root = parse_value(0);
    skip_whitespace();
    if (pos_ < text_.size()) fail("unexpected " + describe(pos_) + " after the top-level value");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const { fail_at(pos_, problem); }
  [[noreturn]] void fail_at(std::size_t pos, const std::string& problem) const {
    const std::size_t column = pos >= line_start_ ? pos - line_start_ + 1 : 1;
    throw FormatError(source_ + ":" + std::to_string(line_) + ":" + std::to_string(column) + ": JSON syntax error: " + problem);
  }

  /// "'x'" for a printable character, "byte 0xNN" otherwise, "end of input" past the end.
  std::string describe(std::size_t pos) const {
    if (pos >= text_.size()) return "end of input";
    const auto c = static_cast<unsigned char>(text_[pos]);
    if (c >= 0x20 && c < 0x7f) return std::string("character '") + static_cast<char>(c) + "'";
    static const char* const kHex = "0123456789ABCDEF";
    return std::string("byte 0x") + kHex[c >> 4] + kHex[c & 15];
  }

  void skip_whitespace() noexcept {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ' ' || c == '\t' || c == '\r') {
        ++pos_;
      } else if (c == '\n') {
        ++pos_;
        ++line_;
        line_start_ = pos_;
      } else {
        break;
      }
    }
  }

  bool is_digit(std::size_t pos) const noexcept { return pos < text_.size() && text_[pos] >= '0' && text_[pos] <= '9'; }

  JsonValue parse_value(int depth) {
    skip_whitespace();
    if (pos_ >= text_.size()) fail("unexpected end of input, expected a value");
    JsonValue value;
    value.line_ = line_;
    value.column_ = static_cast<int>(pos_ - line_start_ + 1);
    const char c = text_[pos_];
    if (c == '{' || c == '[') {
      if (depth >= max_depth_) fail("nesting deeper than " + std::to_string(max_depth_) + " levels");
      if (c == '{') {
        parse_object(value, depth + 1);
      } else {
        parse_array(value, depth + 1);
      }
    } else if (c == '"') {
      value.type_ = JsonValue::Type::string;
      value.string_ = parse_string();
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      value.type_ = JsonValue::Type::number;
      value.number_ = parse_number();
    } else if (c == 't') {
      parse_literal("true");
      value.type_ = JsonValue::Type::boolean;
      value.boolean_ = true;
    } else if (c == 'f') {
      parse_literal("false");
      value.type_ = JsonValue::Type::boolean;
    } else if (c == 'n') {
      parse_literal("null");
    } else {
      fail("unexpected " + describe(pos_) + ", expected a value");
    }
    return value;
  }

  void parse_literal(std::string_view word) {
    if (text_.compare(pos_, word.size(), word) != 0) fail("invalid literal, expected '" + std::string(word) + "'");
    pos_ += word.size();
  }

  void parse_object(JsonValue& value, int depth) {
    value.type_ = JsonValue::Type::object;
    ++pos_;  // '{'
    skip_whitespace();
    if (pos_ < text_.size() && text_[pos_] == '}') {
      ++pos_;
      return;
    }
    std::unordered_set<std::string> keys;
    for (;;) {
      skip_whitespace();
      if (pos_ >= text_.size() || text_[pos_] != '"') fail("unexpected " + describe(pos_) + ", expected a string key");
      const std::size_t key_pos = pos_;
      std::string key = parse_string();
      if (!keys.insert(key).second) fail_at(key_pos, "duplicate key \"" + key + "\"");
      skip_whitespace();
      if (pos_ >= text_.size() || text_[pos_] != ':') fail("unexpected " + describe(pos_) + ", expected ':' after a key");
      ++pos_;
      JsonValue member = parse_value(depth);
      value.members_.emplace_back(std::move(key), std::move(member));
      skip_whitespace();
      if (pos_ < text_.size() && text_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < text_.size() && text_[pos_] == '}') {
        ++pos_;
        return;
      }
      fail("unexpected " + describe(pos_) + ", expected ',' or '}' in an object");
    }
  }

  void parse_array(JsonValue& value, int depth) {
    value.type_ = JsonValue::Type::array;
    ++pos_;  // '['
    skip_whitespace();
    if (pos_ < text_.size() && text_[pos_] == ']') {
      ++pos_;
      return;
    }
    for (;;) {
      value.elements_.push_back(parse_value(depth));
      skip_whitespace();
      if (pos_ < text_.size() && text_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < text_.size() && text_[pos_] == ']') {
        ++pos_;
        return;
      }
      fail("unexpected " + describe(pos_) + ", expected ',' or ']' in an array");
    }
  }

  double parse_number() {
    const std::size_t start = pos_;
    if (text_[pos_] == '-') ++pos_;
    if (!is_digit(pos_)) fail("invalid number, expected a digit");
    if (text_[pos_] == '0') {
      ++pos_;
      if (is_digit(pos_)) fail("invalid number, leading zeros are not allowed");
    } else {
      while (is_digit(pos_)) ++pos_;
    }
    if (pos_ < text_.size() && text_[pos_] == '.') {
      ++pos_;
      if (!is_digit(pos_)) fail("invalid number, expected a digit after '.'");
      while (is_digit(pos_)) ++pos_;
    }
    if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < text_.size() && (text_[pos_] == '+' || text_[pos_] == '-')) ++pos_;
      if (!is_digit(pos_)) fail("invalid number, expected a digit in the exponent");
      while (is_digit(pos_)) ++pos_;
    }
    double number = 0;
    if (!parse_double(text_.substr(start, pos_ - start), number)) fail_at(start, "number out of the range of a double");
    return number;
  }

  unsigned parse_hex4() {
    if (text_.size() - pos_ < 4) fail("truncated \\u escape, expected 4 hex digits");
    unsigned code = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = text_[pos_];
      unsigned digit = 0;
      if (c >= '0' && c <= '9') {
        digit = static_cast<unsigned>(c - '0');
      } else if (c >= 'a' && c <= 'f') {
        digit = static_cast<unsigned>(c - 'a' + 10);
      } else if (c >= 'A' && c <= 'F') {
        digit = static_cast<unsigned>(c - 'A' + 10);
      } else {
        fail("invalid \\u escape: " + describe(pos_) + " is not a hex digit");
      }
      code = code * 16 + digit;
      ++pos_;
    }
    return code;
  }

  static void append_utf8(std::string& out, unsigned code) {
    if (code < 0x80) {
      out += static_cast<char>(code);
    } else if (code < 0x800) {
      out += static_cast<char>(0xC0 | (code >> 6));
      out += static_cast<char>(0x80 | (code & 0x3F));
    } else if (code < 0x10000) {
      out += static_cast<char>(0xE0 | (code >> 12));
      out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (code & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (code >> 18));
      out += static_cast<char>(0x80 | ((code >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (code & 0x3F));
    }
  }

  /// Checks one UTF-8 encoded character at pos_ (lead byte >= 0x80), copies it, advances.
  void copy_utf8(std::string& out) {
    const auto byte = [this](std::size_t i) { return static_cast<unsigned char>(text_[i]); };
    const unsigned lead = byte(pos_);
    std::size_t length = 0;
    unsigned code = 0;
    if (lead >= 0xC2 && lead <= 0xDF) {
      length = 2;
      code = lead & 0x1F;
    } else if (lead >= 0xE0 && lead <= 0xEF) {
      length = 3;
      code = lead & 0x0F;
    } else if (lead >= 0xF0 && lead <= 0xF4) {
      length = 4;
      code = lead & 0x07;
    } else {
      fail("invalid UTF-8 lead " + describe(pos_) + " in a string");
    }
    if (text_.size() - pos_ < length) fail("truncated UTF-8 sequence in a string");
    for (std::size_t k = 1; k < length; ++k) {
      const unsigned continuation = byte(pos_ + k);
      if ((continuation & 0xC0) != 0x80) fail_at(pos_ + k, "invalid UTF-8 continuation " + describe(pos_ + k) + " in a string");
      code = (code << 6) | (continuation & 0x3F);
    }
    const bool overlong = (length == 3 && code < 0x800) || (length == 4 && code < 0x10000);
    if (overlong || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) fail("invalid UTF-8 sequence in a string");
    out.append(text_.data() + pos_, length);
    pos_ += length;
  }

  std::string parse_string() {
    const std::size_t open = pos_;
    ++pos_;  // '"'
    std::string out;
    for (;;) {
      if (pos_ >= text_.size()) fail_at(open, "unterminated string");
      const auto c = static_cast<unsigned char>(text_[pos_]);
      if (c == '"') {
        ++pos_;
        return out;
      }
      if (c < 0x20) fail("raw control character (" + describe(pos_) + ") in a string, it must be escaped");
      if (c >= 0x80) {
        copy_utf8(out);
        continue;
      }
      if (c != '\\') {
        out += static_cast<char>(c);
        ++pos_;
        continue;
      }
      const std::size_t escape = pos_;
      ++pos_;
      if (pos_ >= text_.size()) fail_at(open, "unterminated string");
      const char e = text_[pos_++];
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          unsigned code = parse_hex4();
          if (code >= 0xDC00 && code <= 0xDFFF) fail_at(escape, "unpaired low surrogate in a \\u escape");
          if (code >= 0xD800 && code <= 0xDBFF) {
            if (text_.compare(pos_, 2, "\\u") != 0) fail_at(escape, "high surrogate not followed by a \\u low surrogate");
            pos_ += 2;
            const unsigned low = parse_hex4();
            if (low < 0xDC00 || low > 0xDFFF) fail_at(escape, "high surrogate not followed by a low surrogate");
            code = 0x10000 + ((code - 0xD800) << 10) + (low - 0xDC00);
          }
          append_utf8(out, code);
          break;
        }
        default:
          fail_at(escape, "invalid escape '\\" + std::string(1, e) + "' in a string");
      }
    }
  }

  std::string_view text_;
  const std::string& source_;
  int max_depth_;
  std::size_t pos_ = 0;
  int line_ = 1;
  std::size_t line_start_ = 0;
};

/// A checked view of a value inside a parsed document: remembers the document's source
/// name and the value's path, so that every error says which file, where, and what.
/// Must not outlive the JsonDocument it points into.
class JsonRef {
 public:
  JsonRef(const JsonValue& value, const std::string& source, std::string path = {})
      : value_(&value), source_(&source), path_(std::move(path)) {}

  const JsonValue& value() const noexcept { return *value_; }
  const std::string& source() const noexcept { return *source_; }
  /// "a.b[2]"; empty at the root.
  const std::string& path() const noexcept { return path_; }

  /// Throws FormatError "<source>:<line>:<column>: '<path>': <problem>".
  [[noreturn]] void fail(const std::string& problem) const {
    const std::string what = path_.empty() ? std::string("top-level value") : "'" + path_ + "'";
    throw FormatError(*source_ + ":" + std::to_string(value_->line()) + ":" + std::to_string(value_->column()) + ": " + what + ": " +
                      problem);
  }

  bool is_object() const noexcept { return value_->is_object(); }
  bool is_array() const noexcept { return value_->is_array(); }
  bool is_number() const noexcept { return value_->is_number(); }
  bool is_string() const noexcept { return value_->is_string(); }

  /// The member `key` when this is an object that has it.
  std::optional<JsonRef> find(std::string_view key) const {
    const JsonValue* member = value_->find(key);
    if (member == nullptr) return std::nullopt;
    return JsonRef(*member, *source_, child_path(key));
  }

  /// The member `key`; fails when this is not an object or has no such key.
  JsonRef at(std::string_view key) const {
    expect(JsonValue::Type::object);
    const JsonValue* member = value_->find(key);
    if (member == nullptr) {
      std::string keys;
      for (const JsonValue::Member& m : value_->as_object()) keys += (keys.empty() ? "" : ", ") + m.first;
      fail("missing key \"" + std::string(key) + "\" (keys present: " + (keys.empty() ? std::string("none") : keys) + ")");
    }
    return JsonRef(*member, *source_, child_path(key));
  }

  /// Element `index`; fails when this is not an array or is shorter.
  JsonRef at(std::size_t index) const {
    expect(JsonValue::Type::array);
    const std::vector<JsonValue>& elements = value_->as_array();
    if (index >= elements.size()) {
      fail("expected at least " + std::to_string(index + 1) + " elements, got " + std::to_string(elements.size()));
    }
    return JsonRef(elements[index], *source_, path_ + "[" + std::to_string(index) + "]");
  }

  /// Number of elements of an array.
  std::size_t size() const {
    expect(JsonValue::Type::array);
    return value_->as_array().size();
  }

  /// The members of an object, in file order.
  std::vector<std::pair<std::string, JsonRef>> members() const {
    expect(JsonValue::Type::object);
    std::vector<std::pair<std::string, JsonRef>> out;
    for (const JsonValue::Member& m : value_->as_object()) out.emplace_back(m.first, JsonRef(m.second, *source_, child_path(m.first)));
    return out;
  }

  double number() const {
    expect(JsonValue::Type::number);
    return value_->as_number();
  }

  /// A number that must be an integer within int's range.
  int integer() const {
    const double v = number();
    if (!(v >= static_cast<double>(std::numeric_limits<int>::min()) && v <= static_cast<double>(std::numeric_limits<int>::max())) ||
        v != static_cast<double>(static_cast<long long>(v))) {
      std::ostringstream text;
      text.imbue(std::locale::classic());
      text.precision(17);
      text << v;
      fail("expected an integer, got " + text.str());
    }
    return static_cast<int>(v);
  }

  const std::string& string() const {
    expect(JsonValue::Type::string);
    return value_->as_string();
  }

  bool boolean() const {
    expect(JsonValue::Type::boolean);
    return value_->as_boolean();
  }

  /// A matrix written as an array of equally long arrays of numbers (rows), or as one flat
  /// array of numbers (read as a single row).
  Eigen::MatrixXd matrix() const {
    expect(JsonValue::Type::array);
    const std::vector<JsonValue>& rows = value_->as_array();
    if (rows.empty()) fail("expected a matrix, got an empty array");
    if (rows.front().is_number()) {
      Eigen::MatrixXd M(1, static_cast<Eigen::Index>(rows.size()));
      for (std::size_t c = 0; c < rows.size(); ++c) M(0, static_cast<Eigen::Index>(c)) = at(c).number();
      return M;
    }
    const std::size_t cols = at(std::size_t{0}).size();
    Eigen::MatrixXd M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols));
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const JsonRef row = at(r);
      if (row.size() != cols) {
        fail("expected a matrix with rows of equal length, row 0 has " + std::to_string(cols) + " elements and row " +
             std::to_string(r) + " has " + std::to_string(row.size()));
      }
      for (std::size_t c = 0; c < cols; ++c) M(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = row.at(c).number();
    }
    return M;
  }

  /// matrix() that must be rows x cols: fails with "expected a 3x3 matrix, got 3x2".
  Eigen::MatrixXd matrix(Eigen::Index rows, Eigen::Index cols) const {
    Eigen::MatrixXd M = matrix();
    if (M.rows() != rows || M.cols() != cols) {
      fail("expected a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix, got " + std::to_string(M.rows()) + "x" +
           std::to_string(M.cols()));
    }
    return M;
  }

 private:
  void expect(JsonValue::Type type) const {
    if (value_->type() != type) {
      fail(std::string("expected ") + JsonValue::type_name(type) + ", got " + JsonValue::type_name(value_->type()));
    }
  }

  std::string child_path(std::string_view key) const { return path_.empty() ? std::string(key) : path_ + "." + std::string(key); }

  const JsonValue* value_;
  const std::string* source_;
  std::string path_;
};

/// A parsed document and the name its errors report (usually the file path).
struct JsonDocument {
  std::string source;
  JsonValue root;

  /// Checked access from the root. The reference points into this document.
  JsonRef ref() const { return JsonRef(root, source); }
};

/// Parses `text` (UTF-8). Throws FormatError "<source>:<line>:<column>: JSON syntax error: ...".
inline JsonDocument parse_json(std::string_view text, std::string source, int max_depth = kJsonMaxDepth) {
  JsonDocument document;
  document.source = std::move(source);
  document.root = JsonParser(text, document.source, max_depth).parse_document();
  return document;
}

/// Reads and parses a JSON file; IoError when it cannot be read (`what` names the kind of
/// file in that message), FormatError when it is not valid JSON.
inline JsonDocument read_json_file(const std::string& path, const std::string& what = "JSON file") {
  const std::string text = read_text_file(path, what);
  return parse_json(text, path);
}

}  // namespace lcec::detail
