#include "server/jobs/field_path.h"

#include <google/protobuf/descriptor.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <type_traits>
#include <sstream>
#include <vector>

namespace snowpile::jobs {

namespace pb = google::protobuf;

namespace {

struct Segment {
  std::string name;
  int index = -1;  // for repeated fields
};

bool parse_path(const std::string& path, std::vector<Segment>& out, std::string& error) {
  std::stringstream ss(path);
  std::string part;
  while (std::getline(ss, part, '.')) {
    Segment seg;
    const auto open = part.find('[');
    if (open != std::string::npos) {
      const auto close = part.find(']', open);
      if (close == std::string::npos || close != part.size() - 1) {
        error = "field path '" + path + "': unbalanced '[' in '" + part + "'";
        return false;
      }
      const std::string idx = part.substr(open + 1, close - open - 1);
      int value = -1;
      const auto res = std::from_chars(idx.data(), idx.data() + idx.size(), value);
      if (res.ec != std::errc() || res.ptr != idx.data() + idx.size() || value < 0) {
        error = "field path '" + path + "': index '" + idx + "' is not a non-negative integer";
        return false;
      }
      seg.index = value;
      part = part.substr(0, open);
    }
    if (part.empty()) {
      error = "field path '" + path + "' has an empty segment";
      return false;
    }
    seg.name = part;
    out.push_back(seg);
  }
  if (out.empty()) {
    error = "empty field path";
    return false;
  }
  return true;
}

bool parse_double(const std::string& text, double& out) {
  char* end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size();
}

// An integer field's value in T's range: its digits exactly, or a whole number
// written with an exponent (1e4) up to 2^53, where a double still holds every
// integer. Through a double alone, 2^53 + 1 lost its last digit and a value past
// T's range wrapped (threads = 99999999999 read as 1215752191).
template <class T>
std::string parse_integer(const std::string& text, T& out) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), out);
  const std::string range =
      "out of range: allowed [" + std::to_string(std::numeric_limits<T>::min()) + ", " +
      std::to_string(std::numeric_limits<T>::max()) + "]";
  if (error == std::errc() && end == text.data() + text.size()) return "";
  if (error == std::errc::result_out_of_range && end == text.data() + text.size()) return range;
  double d;
  if (!parse_double(text, d) || d != std::floor(d)) return "not an integer";
  if (std::is_unsigned_v<T> && d < 0) return "not a non-negative integer";
  if (std::fabs(d) > 9007199254740992.0) return "out of range for an exponent: write its digits";
  if (d < static_cast<double>(std::numeric_limits<T>::min()) || d > static_cast<double>(std::numeric_limits<T>::max())) {
    return range;
  }
  out = static_cast<T>(d);
  return "";
}

// Walks to the message holding the last segment; creates sub-messages on the way
// when `create` is set.
const pb::FieldDescriptor* walk(pb::Message*& msg, const std::vector<Segment>& segs, const std::string& path,
                                bool create, std::string& error) {
  for (size_t s = 0; s < segs.size(); ++s) {
    const auto* desc = msg->GetDescriptor();
    const auto* field = desc->FindFieldByName(segs[s].name);
    if (!field) {
      error = "field path '" + path + "': '" + desc->full_name() + "' has no field '" + segs[s].name + "'";
      return nullptr;
    }
    const auto* refl = msg->GetReflection();
    if (s + 1 == segs.size()) {
      if (field->is_repeated() && segs[s].index < 0) {
        error = "field path '" + path + "': '" + segs[s].name + "' is a list; give an index like [0]";
        return nullptr;
      }
      if (field->is_repeated()) {
        const int size = refl->FieldSize(*msg, field);
        if (segs[s].index > size || (!create && segs[s].index >= size)) {
          error = "field path '" + path + "': index " + std::to_string(segs[s].index) + " is past the end of '" +
                  segs[s].name + "' (" + std::to_string(size) + " entries)";
          return nullptr;
        }
      }
      return field;
    }
    if (field->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      error = "field path '" + path + "': '" + segs[s].name + "' is not a message";
      return nullptr;
    }
    if (field->is_repeated()) {
      if (segs[s].index < 0) {
        error = "field path '" + path + "': '" + segs[s].name + "' is a list; give an index like [0]";
        return nullptr;
      }
      const int size = refl->FieldSize(*msg, field);
      if (segs[s].index < size) {
        msg = refl->MutableRepeatedMessage(msg, field, segs[s].index);
      } else if (create && segs[s].index == size) {
        msg = refl->AddMessage(msg, field);
      } else {
        error = "field path '" + path + "': index " + std::to_string(segs[s].index) + " is past the end of '" +
                segs[s].name + "' (" + std::to_string(size) + " entries)";
        return nullptr;
      }
    } else {
      if (!create && !refl->HasField(*msg, field)) {
        error = "field path '" + path + "': '" + segs[s].name + "' is not set";
        return nullptr;
      }
      msg = refl->MutableMessage(msg, field);
    }
  }
  return nullptr;
}

// The shortest text that reads back as the same number: a sweep axis value of 0.05
// showed as 0.050000000000000003 at 17 significant digits.
template <class Real>
std::string shortest_round_trip(Real value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

}  // namespace

std::string set_field(pb::Message& root, const std::string& path, const std::string& value) {
  std::vector<Segment> segs;
  std::string error;
  if (!parse_path(path, segs, error)) return error;
  pb::Message* msg = &root;
  const auto* field = walk(msg, segs, path, true, error);
  if (!field) return error;
  const auto* refl = msg->GetReflection();
  const bool rep = field->is_repeated();
  const int index = segs.back().index;
  const bool append = rep && index == refl->FieldSize(*msg, field);
  auto bad = [&](const std::string& what) { return "field path '" + path + "': '" + value + "' is not " + what; };
  switch (field->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
    case pb::FieldDescriptor::CPPTYPE_FLOAT: {
      double d;
      if (!parse_double(value, d)) return bad("a number");
      if (field->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE) {
        if (append) refl->AddDouble(msg, field, d);
        else if (rep) refl->SetRepeatedDouble(msg, field, index, d);
        else refl->SetDouble(msg, field, d);
      } else {
        if (append) refl->AddFloat(msg, field, static_cast<float>(d));
        else if (rep) refl->SetRepeatedFloat(msg, field, index, static_cast<float>(d));
        else refl->SetFloat(msg, field, static_cast<float>(d));
      }
      return {};
    }
    case pb::FieldDescriptor::CPPTYPE_INT32:
    case pb::FieldDescriptor::CPPTYPE_INT64:
    case pb::FieldDescriptor::CPPTYPE_UINT32:
    case pb::FieldDescriptor::CPPTYPE_UINT64: {
      const auto set = [&](auto parsed, auto setter) -> std::string {
        const std::string error = parse_integer(value, parsed);
        if (!error.empty()) return "field path '" + path + "': '" + value + "' is " + error;
        if (rep) return "field path '" + path + "': lists of integers cannot be set by path";
        (refl->*setter)(msg, field, parsed);
        return {};
      };
      switch (field->cpp_type()) {
        case pb::FieldDescriptor::CPPTYPE_INT32: return set(int32_t{}, &pb::Reflection::SetInt32);
        case pb::FieldDescriptor::CPPTYPE_INT64: return set(int64_t{}, &pb::Reflection::SetInt64);
        case pb::FieldDescriptor::CPPTYPE_UINT32: return set(uint32_t{}, &pb::Reflection::SetUInt32);
        default: return set(uint64_t{}, &pb::Reflection::SetUInt64);
      }
    }
    case pb::FieldDescriptor::CPPTYPE_BOOL: {
      if (rep) return "field path '" + path + "': lists of booleans cannot be set by path";
      if (value == "true" || value == "1") refl->SetBool(msg, field, true);
      else if (value == "false" || value == "0") refl->SetBool(msg, field, false);
      else return bad("true or false");
      return {};
    }
    case pb::FieldDescriptor::CPPTYPE_STRING:
      if (append) refl->AddString(msg, field, value);
      else if (rep) refl->SetRepeatedString(msg, field, index, value);
      else refl->SetString(msg, field, value);
      return {};
    case pb::FieldDescriptor::CPPTYPE_ENUM: {
      if (rep) return "field path '" + path + "': lists of enums cannot be set by path";
      const auto* ev = field->enum_type()->FindValueByName(value);
      if (!ev) {
        std::string names;
        for (int i = 1; i < field->enum_type()->value_count(); ++i) {
          names += (i > 1 ? ", " : "") + field->enum_type()->value(i)->name();
        }
        return "field path '" + path + "': '" + value + "' is not one of " + names;
      }
      refl->SetEnum(msg, field, ev);
      return {};
    }
    case pb::FieldDescriptor::CPPTYPE_MESSAGE:
      return "field path '" + path + "' names a message, not a value; name one of its fields";
  }
  return "field path '" + path + "': unsupported field type";
}

std::optional<int64_t> whole_number(const std::string& text, int64_t lo, int64_t hi) {
  int64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || value < lo || value > hi) return std::nullopt;
  return value;
}

bool get_field(const pb::Message& root, const std::string& path, std::string& value, std::string& error) {
  std::vector<Segment> segs;
  if (!parse_path(path, segs, error)) return false;
  std::unique_ptr<pb::Message> copy(root.New());
  copy->CopyFrom(root);
  pb::Message* msg = copy.get();
  const auto* field = walk(msg, segs, path, false, error);
  if (!field) return false;
  const auto* refl = msg->GetReflection();
  const int index = segs.back().index;
  const bool rep = field->is_repeated();
  std::ostringstream out;
  switch (field->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      out << shortest_round_trip(rep ? refl->GetRepeatedDouble(*msg, field, index) : refl->GetDouble(*msg, field));
      break;
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      out << shortest_round_trip(rep ? refl->GetRepeatedFloat(*msg, field, index) : refl->GetFloat(*msg, field));
      break;
    case pb::FieldDescriptor::CPPTYPE_INT32: out << refl->GetInt32(*msg, field); break;
    case pb::FieldDescriptor::CPPTYPE_INT64: out << refl->GetInt64(*msg, field); break;
    case pb::FieldDescriptor::CPPTYPE_UINT32: out << refl->GetUInt32(*msg, field); break;
    case pb::FieldDescriptor::CPPTYPE_UINT64: out << refl->GetUInt64(*msg, field); break;
    case pb::FieldDescriptor::CPPTYPE_BOOL: out << (refl->GetBool(*msg, field) ? "true" : "false"); break;
    case pb::FieldDescriptor::CPPTYPE_STRING:
      out << (rep ? refl->GetRepeatedString(*msg, field, index) : refl->GetString(*msg, field)); break;
    case pb::FieldDescriptor::CPPTYPE_ENUM: out << refl->GetEnum(*msg, field)->name(); break;
    case pb::FieldDescriptor::CPPTYPE_MESSAGE:
      error = "field path '" + path + "' names a message, not a value";
      return false;
  }
  value = out.str();
  return true;
}

}  // namespace snowpile::jobs
