#pragma once
// The Foxglove WebSocket protocol (subprotocol foxglove.websocket.v1), the part a read-only
// server speaks: the JSON messages it sends (serverInfo, advertise, status), the binary frames
// it sends (Message Data, Time), and the checks of what a client sends. No I/O, no DDS.
//
// Byte layout of the binary frames (all integers little-endian):
//   Message Data  0x01 | subscription id u32 | receive timestamp u64 [ns] | payload
//   Time          0x02 | timestamp u64 [ns]
#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace flexarm::bridge {

inline constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";

// One channel of an advertise message.
struct Channel {
  std::uint32_t id = 0;
  std::string topic;            // e.g. "flexarm/sensor"
  std::string encoding;         // message encoding, e.g. "cdr"
  std::string schema_name;      // e.g. "ilc::SensorSample"
  std::string schema;           // the schema text (here the IDL)
  std::string schema_encoding;  // e.g. "omgidl"
};

// {"op":"serverInfo","name":name,"capabilities":capabilities,"sessionId":session_id}, with
// "metadata": metadata (string to string) when it is not empty.
// Throws only std::bad_alloc.
std::string serverInfoJson(std::string_view name, const std::vector<std::string>& capabilities,
                           std::string_view session_id,
                           const std::map<std::string, std::string>& metadata = {});

// {"op":"advertise","channels":[{id, topic, encoding, schemaName, schema, schemaEncoding}...]}.
// Throws only std::bad_alloc.
std::string advertiseJson(const std::vector<Channel>& channels);

enum class StatusLevel : int { kInfo = 0, kWarning = 1, kError = 2 };

// {"op":"status","level":level,"message":message}. Throws only std::bad_alloc.
std::string statusJson(StatusLevel level, std::string_view message);

// The Message Data frame: 13 header bytes, then `size` bytes of `payload` (may be null when
// size is 0). Throws only std::bad_alloc.
std::string messageDataFrame(std::uint32_t subscription_id, std::uint64_t receive_time_ns,
                             const void* payload, std::size_t size);

// The Time frame (9 bytes). Throws only std::bad_alloc.
std::string timeFrame(std::uint64_t timestamp_ns);

inline constexpr std::size_t kMessageDataHeaderBytes = 13;

// What a client's text message asks for.
enum class ClientOp {
  kSubscribe,    // subscriptions
  kUnsubscribe,  // subscription_ids
  // An op of the protocol that this read-only server does not offer (advertise, unadvertise,
  // getParameters, setParameters, subscribeParameterUpdates, unsubscribeParameterUpdates,
  // subscribeConnectionGraph, unsubscribeConnectionGraph, fetchAsset): answered with an error
  // status, the connection stays.
  kUnsupported,
};

struct Subscription {
  std::uint32_t id = 0;          // chosen by the client
  std::uint32_t channel_id = 0;  // of an advertise
};

struct ClientMessage {
  ClientOp op = ClientOp::kUnsupported;
  std::string op_name;                          // the "op" field as sent
  std::vector<Subscription> subscriptions;      // kSubscribe
  std::vector<std::uint32_t> subscription_ids;  // kUnsubscribe
};

// A client message that does not follow the protocol (not JSON, not an object, no string
// "op", an op the protocol does not have, a missing or ill-typed field); what() says what was
// wrong. The server disconnects such a client.
class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses and checks one text message of a client. Ids must be integers in [0, 2^32). A
// subscribe needs a non-empty array "subscriptions" of objects with "id" and "channelId"; an
// unsubscribe an array "subscriptionIds" (may be empty). Extra fields are ignored.
// Throws ProtocolError naming what is wrong (and std::bad_alloc).
ClientMessage parseClientMessage(std::string_view text);

// How a binary frame of a client is described in a log line, e.g. "binary frame of 12 bytes
// (opcode 0x01, client message data)": a read-only server takes no binary frames. Throws only
// std::bad_alloc.
std::string describeClientBinaryFrame(const std::string& frame);

}  // namespace flexarm::bridge
