// json: the one strict JSON-to-message parser for what users type (the client's manifest, the
// HTTP gateway's request bodies). Unknown keys are errors, so a typo such as "wieght" cannot
// silently drop a weight; so is a key protobuf's own parser accepts without naming a field.
//
// Thread-safety: a pure function.
#pragma once

#include <string>

#include <google/protobuf/message.h>

#include "rescueplan/core/status.h"

namespace rescueplan::api {

// Parses `json` into `message` (cleared first). On error, kInvalidArgument with protobuf's
// message (its text excerpt and caret lines included: callers that show one line cut them), or,
// for a key that names no field, "<path>: a key names no field (\"\" is not a field name)", where
// <path> is the JSON path of the object ("hypotheses[0]").
Status ParseJsonStrict(const std::string& json, google::protobuf::Message* message);

}  // namespace rescueplan::api
