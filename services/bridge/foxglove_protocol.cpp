#include "bridge/foxglove_protocol.hpp"

#include <array>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

namespace flexarm::bridge {
namespace {

using nlohmann::json;

void putLe(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

// The protocol's ops that a read-only server without parameters, services, connection graph
// and assets does not offer.
constexpr std::array<std::string_view, 9> kUnsupportedOps = {"advertise",
                                                             "unadvertise",
                                                             "getParameters",
                                                             "setParameters",
                                                             "subscribeParameterUpdates",
                                                             "unsubscribeParameterUpdates",
                                                             "subscribeConnectionGraph",
                                                             "unsubscribeConnectionGraph",
                                                             "fetchAsset"};

// A client's value as JSON text for a log line, at most 64 characters.
std::string shown(const json& v) {
  std::string text = v.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > 64) text = text.substr(0, 61) + "...";
  return text;
}

std::uint32_t idField(const json& object, const char* field, const std::string& where) {
  const auto it = object.find(field);
  if (it == object.end()) throw ProtocolError(where + ": no \"" + field + "\"");
  if (!it->is_number_integer() && !it->is_number_unsigned())
    throw ProtocolError(where + ": \"" + field + "\" is not an integer (" + shown(*it) + ")");
  if (it->is_number_unsigned()) {
    const auto v = it->get<std::uint64_t>();
    if (v > std::numeric_limits<std::uint32_t>::max())
      throw ProtocolError(where + ": \"" + field + "\" " + std::to_string(v) +
                          " is out of range 0 .. 4294967295");
    return static_cast<std::uint32_t>(v);
  }
  const auto v = it->get<std::int64_t>();
  if (v < 0 || v > static_cast<std::int64_t>(std::numeric_limits<std::uint32_t>::max()))
    throw ProtocolError(where + ": \"" + field + "\" " + std::to_string(v) +
                        " is out of range 0 .. 4294967295");
  return static_cast<std::uint32_t>(v);
}

const json& arrayField(const json& object, const char* field, const std::string& op) {
  const auto it = object.find(field);
  if (it == object.end()) throw ProtocolError(op + ": no \"" + field + "\"");
  if (!it->is_array()) throw ProtocolError(op + ": \"" + field + "\" is not an array");
  return *it;
}

}  // namespace

std::string serverInfoJson(std::string_view name, const std::vector<std::string>& capabilities,
                           std::string_view session_id,
                           const std::map<std::string, std::string>& metadata) {
  json info{{"op", "serverInfo"},
            {"name", name},
            {"capabilities", capabilities},
            {"sessionId", session_id}};
  if (!metadata.empty()) info["metadata"] = metadata;
  return info.dump();
}

std::string advertiseJson(const std::vector<Channel>& channels) {
  json list = json::array();
  for (const Channel& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", std::move(list)}}.dump();
}

std::string statusJson(StatusLevel level, std::string_view message) {
  // Invalid UTF-8 in the message (a client's bytes quoted back) is replaced, not thrown.
  return json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
}

std::string messageDataFrame(std::uint32_t subscription_id, std::uint64_t receive_time_ns,
                             const void* payload, std::size_t size) {
  std::string out;
  out.reserve(kMessageDataHeaderBytes + size);
  out.push_back('\x01');
  putLe(out, subscription_id, 4);
  putLe(out, receive_time_ns, 8);
  if (size > 0) out.append(static_cast<const char*>(payload), size);
  return out;
}

std::string timeFrame(std::uint64_t timestamp_ns) {
  std::string out;
  out.reserve(9);
  out.push_back('\x02');
  putLe(out, timestamp_ns, 8);
  return out;
}

ClientMessage parseClientMessage(std::string_view text) {
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    throw ProtocolError(std::string("not JSON (") + e.what() + ")");
  }
  if (!j.is_object()) throw ProtocolError("not a JSON object but " + std::string(j.type_name()));
  const auto op_it = j.find("op");
  if (op_it == j.end()) throw ProtocolError("no \"op\"");
  if (!op_it->is_string()) throw ProtocolError("\"op\" is not a string (" + shown(*op_it) + ")");
  ClientMessage m;
  m.op_name = op_it->get<std::string>();
  if (m.op_name == "subscribe") {
    m.op = ClientOp::kSubscribe;
    const json& list = arrayField(j, "subscriptions", m.op_name);
    if (list.empty()) throw ProtocolError("subscribe: \"subscriptions\" is empty");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string where = "subscribe: subscriptions[" + std::to_string(i) + "]";
      if (!list[i].is_object()) throw ProtocolError(where + " is not an object");
      m.subscriptions.push_back(
          {idField(list[i], "id", where), idField(list[i], "channelId", where)});
    }
    return m;
  }
  if (m.op_name == "unsubscribe") {
    m.op = ClientOp::kUnsubscribe;
    const json& list = arrayField(j, "subscriptionIds", m.op_name);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const json wrapper = {{"id", list[i]}};
      m.subscription_ids.push_back(
          idField(wrapper, "id", "unsubscribe: subscriptionIds[" + std::to_string(i) + "]"));
    }
    return m;
  }
  for (std::string_view op : kUnsupportedOps) {
    if (m.op_name == op) {
      m.op = ClientOp::kUnsupported;
      return m;
    }
  }
  throw ProtocolError("unknown op " + shown(*op_it));
}

std::string describeClientBinaryFrame(const std::string& frame) {
  std::string what = "binary frame of " + std::to_string(frame.size()) + " bytes";
  if (frame.empty()) return what;
  const auto opcode = static_cast<unsigned char>(frame[0]);
  char hex[8];
  std::snprintf(hex, sizeof hex, "0x%02x", opcode);
  const char* name = opcode == 0x01   ? ", client message data"
                     : opcode == 0x02 ? ", service call request"
                                      : "";
  return what + " (opcode " + hex + name + ")";
}

}  // namespace flexarm::bridge
