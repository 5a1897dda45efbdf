#include "study/study_json.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace granular {
namespace {

namespace pb = google::protobuf;

std::string join_path(const std::string& prefix, std::string_view name) {
  if (prefix.empty()) return std::string(name);
  std::string path = prefix;
  path += '.';
  path += name;
  return path;
}

bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

// The field path named by one of protobuf's JSON parse messages (protobuf 3.21):
//   "(solver.time_step): invalid value ..."         -> "solver.time_step"
//   "(custom_lambda[0]) bogus: Cannot find field."  -> "custom_lambda[0].bogus"
//   "bogus: Cannot find field."                     -> "bogus"
//   "solver: Proto field is not repeating, ..."     -> "solver"
//   "(solver): invalid value oneof field '_theta' is already set. ..." -> "solver.theta"
//   "Unexpected end of string. ..."                 -> ""
// Best effort: a message in another shape gives "" (and is still quoted in full).
std::string field_of_protobuf_message(std::string_view message) {
  std::string prefix;
  if (!message.empty() && message.front() == '(') {
    const std::size_t close = message.find(')');
    if (close == std::string_view::npos) return "";
    prefix = std::string(message.substr(1, close - 1));
    message.remove_prefix(close + 1);
  }
  // A proto3 optional field given twice: "(solver): invalid value oneof field '_time_step'
  // is already set. ..." (the synthetic oneof of field x is named _x).
  constexpr std::string_view kOneof = "oneof field '_";
  if (const std::size_t at = message.find(kOneof); at != std::string_view::npos) {
    const std::size_t begin = at + kOneof.size();
    std::size_t end = begin;
    while (end < message.size() && is_name_char(message[end]))
      ++end;
    if (end > begin && message.substr(end).starts_with("' is already set")) {
      return join_path(prefix, message.substr(begin, end - begin));
    }
  }
  // "(solver) bogus: Cannot find field." or "bogus: Cannot find field."
  if (!prefix.empty()) {
    if (message.empty() || message.front() != ' ') return prefix;
    message.remove_prefix(1);
  }
  std::size_t n = 0;
  while (n < message.size() && is_name_char(message[n]))
    ++n;
  if (n == 0 || n >= message.size() || message[n] != ':') return prefix;
  return join_path(prefix, message.substr(0, n));
}

// The field that protobuf's JSON parser reads for `key`: by .proto name or by JSON name.
const pb::FieldDescriptor* find_field(const pb::Descriptor& message, std::string_view key) {
  for (int i = 0; i < message.field_count(); ++i) {
    const pb::FieldDescriptor* field = message.field(i);
    if (field->name() == key || field->json_name() == key) return field;
  }
  return nullptr;
}

// A second, strict pass over text that protobuf has already accepted. protobuf 3.21's JSON
// parser is lenient where a study must not be: it takes unquoted keys and single quotes,
// keeps the last of two values given for one field (also when spelled "sizeSpans" and
// "size_spans"), drops nulls inside lists and takes a single value for a list. This pass
// refuses all of those, naming the field.
class StrictJsonCheck final : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::optional<StudyError> error;

  bool null() override { return scalar(true); }
  bool boolean(bool) override { return scalar(false); }
  bool number_integer(number_integer_t) override { return scalar(false); }
  bool number_unsigned(number_unsigned_t) override { return scalar(false); }
  bool number_float(number_float_t, const string_t&) override { return scalar(false); }
  bool string(string_t&) override { return scalar(false); }
  bool binary(binary_t&) override { return scalar(false); }

  bool start_object(std::size_t) override {
    if (stack_.empty()) {
      Frame root;
      root.message = granular::v1::Study::descriptor();
      stack_.push_back(std::move(root));
      return true;
    }
    std::string path;
    const pb::FieldDescriptor* field = nullptr;
    if (!element_start(path, field)) return false;
    Frame object;
    object.message = field != nullptr ? field->message_type() : nullptr;
    object.path = std::move(path);
    stack_.push_back(std::move(object));
    return true;
  }

  bool key(string_t& name) override {
    Frame& object = stack_.back();
    const pb::FieldDescriptor* field = nullptr;
    if (object.message != nullptr) {
      field = find_field(*object.message, name);
    }
    object.field = field;
    object.value_path = join_path(object.path, field != nullptr ? field->name() : name);
    if (field == nullptr) return true;
    for (const auto& [seen, spelling] : object.seen) {
      if (seen == field) {
        return fail(object.value_path, object.value_path + " is given twice (as \"" + spelling +
                                           "\" and \"" + name + "\")");
      }
    }
    object.seen.emplace_back(field, name);
    return true;
  }

  bool end_object() override {
    stack_.pop_back();
    return true;
  }

  bool start_array(std::size_t) override {
    if (stack_.empty()) return fail("", "invalid study JSON: the root must be an object");
    Frame& parent = stack_.back();
    Frame list;
    list.is_array = true;
    if (parent.is_array) {
      // No field of a study is a list of lists; protobuf's parser would flatten one.
      const std::string path = parent.path + "[" + std::to_string(parent.next_index) + "]";
      return fail(path, path + " is a list inside a list (each entry must be a single value)");
    }
    list.field = parent.field;
    list.path = parent.value_path;
    stack_.push_back(std::move(list));
    return true;
  }

  bool end_array() override {
    stack_.pop_back();
    return true;
  }

  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) override {
    return fail("", std::string("invalid study JSON: ") + e.what());
  }

 private:
  struct Frame {
    bool is_array = false;
    const pb::Descriptor* message = nullptr;  // object frames; null when not known
    // Object frames: the field of the key just read (null when not known); array frames: the
    // repeated field the list belongs to.
    const pb::FieldDescriptor* field = nullptr;
    std::string path;        // of this object or list
    std::string value_path;  // object frames: of the value of the key just read
    std::vector<std::pair<const pb::FieldDescriptor*, std::string>> seen;  // field, spelling
    std::size_t next_index = 0;                                            // array frames
  };

  bool fail(std::string field, const std::string& message) {
    error.emplace(std::move(field), message);
    return false;
  }

  // Where a value (object or scalar) starts inside the top frame: its path, and the field it
  // belongs to. Refuses a single value for a repeated field.
  bool element_start(std::string& path, const pb::FieldDescriptor*& field) {
    Frame& parent = stack_.back();
    if (parent.is_array) {
      path = parent.path + "[" + std::to_string(parent.next_index++) + "]";
      field = parent.field;
      return true;
    }
    path = parent.value_path;
    field = parent.field;
    if (field != nullptr && field->is_repeated()) {
      return fail(path, path + " must be a list (got a single value)");
    }
    return true;
  }

  bool scalar(bool is_null) {
    if (stack_.empty()) return fail("", "invalid study JSON: the root must be an object");
    if (is_null) {
      const Frame& parent = stack_.back();
      if (!parent.is_array) return true;  // a null field value: not given
      const std::string path = parent.path + "[" + std::to_string(parent.next_index) + "]";
      return fail(path, path + " is null (a list may not hold nulls)");
    }
    std::string path;
    const pb::FieldDescriptor* field = nullptr;
    return element_start(path, field);
  }

  std::vector<Frame> stack_;
};

// The bounds of study_json_limits.hpp, checked in one pass over the text before any parser
// runs, in constant memory: the parsers' memory then stays proportional to the text (a parser's
// memory may grow with the square of the depth: a path per level).
void check_bounds(std::string_view json) {
  if (json.size() > kMaxStudyJsonBytes)
    throw StudyError("", "invalid study JSON: " + std::to_string(json.size()) +
                             " bytes, more than the limit of " +
                             std::to_string(kMaxStudyJsonBytes));
  // Entries counted per open list (objects need no count: a key appears once, checked later).
  std::array<std::size_t, kMaxStudyJsonDepth + 1> entries{};
  std::array<bool, kMaxStudyJsonDepth + 1> is_list{};
  std::size_t depth = 0;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    switch (c) {
      case '"':
        in_string = true;
        break;
      case '\'':
      case '/':
        // Not JSON (protobuf's parser takes single-quoted strings, and a quote inside either
        // would hide the brackets after it from this scan): refused here, before any parser.
        throw StudyError("", std::string("invalid study JSON: ") +
                                 (c == '/' ? "a comment" : "a single quote") + " at byte " +
                                 std::to_string(i) + " (JSON has neither)");
      case '[':
      case '{':
        if (depth == kMaxStudyJsonDepth)
          throw StudyError("", "invalid study JSON: nested deeper than the limit of " +
                                   std::to_string(kMaxStudyJsonDepth) + " levels (at byte " +
                                   std::to_string(i) + ")");
        ++depth;
        is_list[depth] = c == '[';
        entries[depth] = 1;
        break;
      case ']':
      case '}':
        if (depth > 0) --depth;  // unbalanced text is the parsers' to report
        break;
      case ',':
        if (depth > 0 && is_list[depth] && ++entries[depth] > kMaxStudyJsonListEntries)
          throw StudyError("", "invalid study JSON: a list of more than " +
                                   std::to_string(kMaxStudyJsonListEntries) + " entries (at byte " +
                                   std::to_string(i) + ")");
        break;
      default:
        break;
    }
  }
}

}  // namespace

std::size_t first_invalid_utf8(std::string_view text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = p[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    // The length of the sequence and the range its second byte must be in (which rules out
    // overlong forms, surrogates and code points above U+10FFFF).
    std::size_t length = 0;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c >= 0xC2 && c <= 0xDF) {
      length = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      length = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      length = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    if (i + length > n || p[i + 1] < lo || p[i + 1] > hi) return i;
    for (std::size_t k = 2; k < length; ++k)
      if (p[i + k] < 0x80 || p[i + k] > 0xBF) return i;
    i += length;
  }
  return std::string_view::npos;
}

granular::v1::Study parse_study_json(std::string_view json) {
  check_bounds(json);
  if (const std::size_t bad = first_invalid_utf8(json); bad != std::string_view::npos)
    throw StudyError("", "invalid study JSON: not UTF-8 at byte " + std::to_string(bad));
  granular::v1::Study study;
  pb::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  options.case_insensitive_enum_parsing = false;
  const auto status =
      pb::util::JsonStringToMessage(pb::StringPiece(json.data(), json.size()), &study, options);
  if (!status.ok()) {
    std::string message(status.message());
    if (message.starts_with(": ")) message.erase(0, 2);  // ": Root element must be a message."
    throw StudyError(field_of_protobuf_message(message), "invalid study JSON: " + message);
  }
  StrictJsonCheck check;
  if (!nlohmann::json::sax_parse(json.begin(), json.end(), &check)) {
    if (check.error) throw *check.error;
    throw StudyError("", "invalid study JSON");
  }
  return study;
}

std::string study_to_json(const granular::v1::Study& study) {
  pb::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = false;
  options.always_print_primitive_fields = false;
  std::string json;
  const auto status = pb::util::MessageToJsonString(study, &json, options);
  if (!status.ok()) {
    throw StudyError("", "cannot write the study as JSON: " + std::string(status.message()));
  }
  return json;
}

}  // namespace granular
