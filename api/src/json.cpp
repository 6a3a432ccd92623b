#include "rescueplan/api/json.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/unknown_field_set.h>
#include <google/protobuf/util/json_util.h>

namespace rescueplan::api {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

// The JSON path of the first message (depth first) that holds unknown fields, or "" if none does.
// protobuf 3.21's JSON parser rejects an empty key at the top level ("Proto fields must have a
// name") but, inside an element of a repeated field, files `"": {}` as an unknown field instead
// (found by tests/fuzz/manifest_fuzz.cpp: {"hypotheses":[{"":{}}]} parsed, and did not read back as
// itself). JSON input never legitimately carries unknown fields, so any of them is that key.
bool FindUnknown(const Message& message, const std::string& path, std::string* where) {
  const google::protobuf::Reflection* r = message.GetReflection();
  if (!r->GetUnknownFields(message).empty()) {
    *where = path.empty() ? "the top-level object" : path;
    return true;
  }
  const google::protobuf::Descriptor* d = message.GetDescriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE || f->is_map()) continue;
    const std::string name = (path.empty() ? "" : path + ".") + f->json_name();
    if (f->is_repeated()) {
      for (int k = 0; k < r->FieldSize(message, f); ++k)
        if (FindUnknown(r->GetRepeatedMessage(message, f, k), name + "[" + std::to_string(k) + "]",
                        where))
          return true;
    } else if (r->HasField(message, f) && FindUnknown(r->GetMessage(message, f), name, where)) {
      return true;
    }
  }
  return false;
}

}  // namespace

Status ParseJsonStrict(const std::string& json, Message* message) {
  message->Clear();
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, message, options);
  if (!status.ok()) return Status::InvalidArgument(std::string(status.message()));
  std::string where;
  if (FindUnknown(*message, "", &where)) {
    message->Clear();
    return Status::InvalidArgument(where + ": a key names no field (\"\" is not a field name)");
  }
  return Status::Ok();
}

}  // namespace rescueplan::api
