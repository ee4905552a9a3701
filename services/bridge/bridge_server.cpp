#include "bridge/bridge_server.hpp"

#ifndef ASIO_STANDALONE
#define ASIO_STANDALONE
#endif
#include <spdlog/spdlog.h>
#include <time.h>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <algorithm>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>

#include "bridge/client_session.hpp"
#include "bridge/http_files.hpp"

namespace flexarm::bridge {
namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
namespace close_code = websocketpp::close::status;

std::uint64_t realtimeNs() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

// SO_SNDBUF of every connection (Linux doubles it): the kernel's share of a slow client.
constexpr int kSocketSendBufferBytes = 128 * 1024;

// A WebSocket close reason is at most 123 bytes.
std::string closeReason(const std::string& text) {
  return text.size() <= 120 ? text : text.substr(0, 117) + "...";
}

}  // namespace

void BridgeServerOptions::validate() const {
  auto bad = [](const std::string& field, const std::string& value, const char* why) {
    throw std::invalid_argument("bridge: " + field + " " + value + ": " + why);
  };
  if (bind_address.empty()) bad("bind_address", "\"\"", "must name an address");
  if (max_client_buffer_bytes == 0) bad("max_client_buffer_bytes", "0", "must be > 0");
  if (max_queue_bytes == 0) bad("max_queue_bytes", "0", "must be > 0");
  if (max_frame_bytes == 0) bad("max_frame_bytes", "0", "must be > 0");
  if (max_clients == 0) bad("max_clients", "0", "must be > 0");
  if (time_period.count() <= 0)
    bad("time_period", std::to_string(time_period.count()) + " ms", "must be > 0");
  if (report_period.count() <= 0)
    bad("report_period", std::to_string(report_period.count()) + " ms", "must be > 0");
}

struct BridgeServer::Impl {
  struct Client {
    std::uint64_t number = 0;
    std::string peer;  // "127.0.0.1:54321"
    ClientSession session;
    std::string disconnect_reason;  // set when the bridge disconnects it
    std::chrono::steady_clock::time_point since;
  };

  BridgeServerOptions options;
  std::vector<Channel> channels;
  std::vector<std::uint32_t> channel_ids;
  std::string advertise;
  std::string server_info;
  SampleQueue queue;
  asio::io_context io;
  WsServer ws;
  asio::steady_timer time_timer{io};
  asio::steady_timer report_timer{io};
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;  // I/O thread only
  std::uint64_t next_client = 1;
  std::uint64_t reported_queue_dropped = 0;
  bool stopping = false;
  std::thread thread;

  mutable std::mutex counters_mutex;
  BridgeCounters totals;

  Impl(BridgeServerOptions o, std::vector<Channel> c)
      : options(std::move(o)), channels(std::move(c)), queue(options.max_queue_bytes) {
    for (const Channel& ch : channels) channel_ids.push_back(ch.id);
    advertise = advertiseJson(channels);
    server_info =
        serverInfoJson("flexarm-bridge", {"time"}, std::to_string(realtimeNs()), options.metadata);
  }

  template <class F>
  void count(F&& f) noexcept {
    std::lock_guard<std::mutex> lock(counters_mutex);
    f(totals);
  }

  std::string peerOf(const WsServer::connection_ptr& con) {
    try {
      return con->get_remote_endpoint();
    } catch (...) {
      return "?";
    }
  }

  std::string describe(const Client& c) {
    return "client " + std::to_string(c.number) + " (" + c.peer + ")";
  }

  void setUp() {
    ws.clear_access_channels(websocketpp::log::alevel::all);
    ws.clear_error_channels(websocketpp::log::elevel::all);
    ws.init_asio(&io);
    ws.set_reuse_addr(true);
    ws.set_max_message_size(options.max_frame_bytes);
    ws.set_max_http_body_size(options.max_frame_bytes);
    ws.set_validate_handler([this](Hdl h) { return onValidate(h); });
    ws.set_open_handler([this](Hdl h) { onOpen(h); });
    ws.set_message_handler([this](Hdl h, WsServer::message_ptr m) { onMessage(h, m); });
    ws.set_close_handler([this](Hdl h) { onClosed(h, false); });
    ws.set_fail_handler([this](Hdl h) { onClosed(h, true); });
    ws.set_http_handler([this](Hdl h) { onHttp(h); });
  }

  std::uint16_t listen() {
    asio::error_code ec;
    const asio::ip::address address = asio::ip::make_address(options.bind_address, ec);
    if (ec)
      throw std::runtime_error("bridge: --bind " + options.bind_address +
                               " is not an IP address (" + ec.message() + ")");
    const asio::ip::tcp::endpoint endpoint(address, options.port);
    websocketpp::lib::error_code wec;
    ws.listen(endpoint, wec);
    if (wec)
      throw std::runtime_error("bridge: cannot listen on " + options.bind_address + ":" +
                               std::to_string(options.port) + ": " + wec.message());
    ws.start_accept(wec);
    if (wec)
      throw std::runtime_error("bridge: cannot accept on " + options.bind_address + ":" +
                               std::to_string(options.port) + ": " + wec.message());
    asio::error_code lec;
    const auto local = ws.get_local_endpoint(lec);
    return lec ? options.port : local.port();
  }

  bool onValidate(Hdl h) {
    const WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    if (clients.size() >= options.max_clients) {
      spdlog::warn("refused the WebSocket handshake of {}: {} clients connected, at most {}",
                   peerOf(con), clients.size(), options.max_clients);
      count([](BridgeCounters& t) { ++t.refused; });
      con->set_status(websocketpp::http::status_code::service_unavailable);
      con->set_body("at most " + std::to_string(options.max_clients) +
                    " clients at once (flexarm-bridge --max-clients)\n");
      return false;
    }
    const std::vector<std::string>& offered = con->get_requested_subprotocols();
    if (std::find(offered.begin(), offered.end(), std::string(kSubprotocol)) != offered.end()) {
      con->select_subprotocol(std::string(kSubprotocol));
      return true;
    }
    std::string list;
    for (const std::string& p : offered) list += (list.empty() ? "" : ", ") + p;
    spdlog::warn("refused the WebSocket handshake of {}: subprotocol {} offered, {} required",
                 peerOf(con), offered.empty() ? std::string("none") : "'" + list + "'",
                 kSubprotocol);
    count([](BridgeCounters& t) { ++t.refused; });
    con->set_status(websocketpp::http::status_code::bad_request);
    con->set_body(std::string("the WebSocket subprotocol ") + std::string(kSubprotocol) +
                  " is required\n");
    return false;
  }

  void onOpen(Hdl h) {
    const WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    // A fixed kernel send buffer, so that what a client leaves unread is bounded there too
    // (Linux's autotuning grows it to megabytes on loopback); no Nagle delay.
    asio::error_code sec;
    con->get_socket().set_option(asio::socket_base::send_buffer_size(kSocketSendBufferBytes), sec);
    con->get_socket().set_option(asio::ip::tcp::no_delay(true), sec);
    Client c{next_client++, peerOf(con),
             ClientSession(channel_ids, options.max_client_buffer_bytes), "",
             std::chrono::steady_clock::now()};
    spdlog::info("{} connected; advertising {} channels", describe(c), channels.size());
    clients.emplace(h, std::move(c));
    count([](BridgeCounters& t) { ++t.clients; });
    websocketpp::lib::error_code ec;
    ws.send(h, server_info, websocketpp::frame::opcode::text, ec);
    if (!ec) ws.send(h, advertise, websocketpp::frame::opcode::text, ec);
  }

  void sendStatus(Hdl h, StatusLevel level, const std::string& message) {
    websocketpp::lib::error_code ec;
    ws.send(h, statusJson(level, message), websocketpp::frame::opcode::text, ec);
  }

  // Answers `reason` with an error status, then closes the connection.
  void disconnect(Hdl h, Client& c, const std::string& reason, close_code::value code) {
    if (!c.disconnect_reason.empty()) return;
    c.disconnect_reason = reason;
    spdlog::warn("{} disconnected: {}", describe(c), reason);
    count([](BridgeCounters& t) { ++t.refused; });
    sendStatus(h, StatusLevel::kError, reason + "; disconnecting");
    websocketpp::lib::error_code ec;
    ws.close(h, code, closeReason(reason), ec);
  }

  void onMessage(Hdl h, const WsServer::message_ptr& m) {
    const auto it = clients.find(h);
    if (it == clients.end() || !it->second.disconnect_reason.empty()) return;
    Client& c = it->second;
    if (m->get_opcode() != websocketpp::frame::opcode::text) {
      disconnect(h, c,
                 describeClientBinaryFrame(m->get_payload()) +
                     ": the bridge is read-only and takes no binary frames",
                 close_code::unsupported_data);
      return;
    }
    ClientMessage message;
    try {
      message = parseClientMessage(m->get_payload());
    } catch (const ProtocolError& e) {
      disconnect(h, c, std::string("bad message: ") + e.what(), close_code::policy_violation);
      return;
    } catch (const std::exception& e) {
      disconnect(h, c, std::string("bad message: ") + e.what(),
                 close_code::internal_endpoint_error);
      return;
    }
    for (const std::string& error : c.session.apply(message)) {
      spdlog::warn("{}: {}", describe(c), error);
      sendStatus(h, StatusLevel::kError, error);
    }
    if (message.op != ClientOp::kUnsupported)
      spdlog::debug("{}: {} ({} subscriptions now)", describe(c), message.op_name,
                    c.session.subscriptionCount());
  }

  void onClosed(Hdl h, bool failed) {
    const auto it = clients.find(h);
    const WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    if (it == clients.end()) {
      // A handshake that never completed (refused above, or broken off).
      if (failed && con->get_ec() &&
          con->get_response_code() != websocketpp::http::status_code::bad_request)
        spdlog::debug("connection from {} failed before its handshake: {}", peerOf(con),
                      con->get_ec().message());
      return;
    }
    Client& c = it->second;
    const SendBudget& b = c.session.budget();
    std::string how;
    if (!c.disconnect_reason.empty()) {
      how = "disconnected by the bridge (" + c.disconnect_reason + ")";
    } else if (failed) {
      how = "failed: " + con->get_ec().message();
    } else if (con->get_local_close_code() == close_code::message_too_big) {
      how = "disconnected: a frame above the " + std::to_string(options.max_frame_bytes) +
            "-byte limit (WebSocket close 1009)";
      spdlog::warn("{} disconnected: it sent a frame above the {}-byte limit", describe(c),
                   options.max_frame_bytes);
      count([](BridgeCounters& t) { ++t.refused; });
    } else if (con->get_local_close_code() == close_code::abnormal_close) {
      how = "connection lost (" + con->get_local_close_reason() + ")";
    } else if (con->get_local_close_code() != close_code::normal &&
               con->get_local_close_code() != close_code::going_away &&
               con->get_local_close_code() != close_code::no_status) {
      how = "disconnected: protocol error (WebSocket close " +
            std::to_string(con->get_local_close_code()) + ", " + con->get_local_close_reason() +
            ")";
      spdlog::warn("{} {}", describe(c), how);
      count([](BridgeCounters& t) { ++t.refused; });
    } else {
      how = "closed (code " + std::to_string(con->get_remote_close_code()) + ")";
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - c.since).count();
    spdlog::info(
        "{} {} after {:.1f} s: sent {} messages ({} bytes), dropped {} ({} bytes) over "
        "its {}-byte buffer",
        describe(c), how, seconds, b.sentFrames(), b.sentBytes(), b.droppedFrames(),
        b.droppedBytes(), b.maxBytes());
    clients.erase(it);
  }

  void onHttp(Hdl h) {
    const WsServer::connection_ptr con = ws.get_con_from_hdl(h);
    const std::string& method = con->get_request().get_method();
    const std::string& target = con->get_resource();
    con->append_header("Cache-Control", "no-cache");
    if (method != "GET" && method != "HEAD") {
      con->set_status(websocketpp::http::status_code::method_not_allowed);
      con->append_header("Allow", "GET, HEAD");
      return;
    }
    std::optional<std::string> body;
    std::string type;
    if (const std::optional<HttpFile> f =
            resolveHttpTarget(target, options.web_root, options.vendor_dir)) {
      const bool vendor = target.rfind("/vendor/", 0) == 0;
      body = readHttpFile(*f, vendor ? options.vendor_dir : options.web_root);
      type = f->content_type;
    }
    if (!body) {
      spdlog::debug("HTTP {} {} from {}: 404", method, target, peerOf(con));
      con->set_status(websocketpp::http::status_code::not_found);
      con->append_header("Content-Type", "text/plain; charset=utf-8");
      con->set_body("not found\n");
      return;
    }
    spdlog::debug("HTTP {} {} from {}: 200, {} bytes", method, target, peerOf(con), body->size());
    con->set_status(websocketpp::http::status_code::ok);
    con->append_header("Content-Type", type);
    con->set_body(method == "HEAD" ? std::string() : std::move(*body));
  }

  // The I/O thread: every queued sample to every client subscribed to its channel.
  void dispatch() noexcept {
    try {
      std::vector<OutgoingSample> samples = queue.takeAll();
      std::uint64_t sent = 0, dropped = 0;
      for (const OutgoingSample& s : samples) {
        for (auto& [h, c] : clients) {
          if (!c.disconnect_reason.empty()) continue;
          for (const std::uint32_t sub : c.session.subscriptionsOf(s.channel_id)) {
            const std::size_t size = kMessageDataHeaderBytes + s.cdr.size();
            const WsServer::connection_ptr con = ws.get_con_from_hdl(h);
            if (!c.session.budget().admit(con->get_buffered_amount(), size)) {
              ++dropped;
              continue;
            }
            const std::string frame =
                messageDataFrame(sub, s.receive_time_ns, s.cdr.data(), s.cdr.size());
            (void)con->send(frame.data(), frame.size(), websocketpp::frame::opcode::binary);
            ++sent;
          }
        }
      }
      count([&](BridgeCounters& t) {
        t.sent += sent;
        t.client_dropped += dropped;
      });
    } catch (const std::exception& e) {
      spdlog::error("bridge: dispatch failed: {}", e.what());
    }
  }

  void sendTime() noexcept {
    try {
      const std::string frame = timeFrame(realtimeNs());
      for (auto& [h, c] : clients) {
        if (!c.disconnect_reason.empty()) continue;
        const WsServer::connection_ptr con = ws.get_con_from_hdl(h);
        if (con->get_buffered_amount() + frame.size() > options.max_client_buffer_bytes) continue;
        websocketpp::lib::error_code ec;
        ws.send(h, frame.data(), frame.size(), websocketpp::frame::opcode::binary, ec);
      }
    } catch (const std::exception& e) {
      spdlog::error("bridge: time frame failed: {}", e.what());
    }
  }

  void report() noexcept {
    try {
      for (auto& [h, c] : clients) {
        const std::uint64_t n = c.session.budget().takeNewlyDropped();
        if (n == 0) continue;
        const WsServer::connection_ptr con = ws.get_con_from_hdl(h);
        spdlog::warn(
            "{}: {} messages dropped in the last {} s ({} in all; {} bytes unsent, "
            "at most {}): it reads too slowly",
            describe(c), n, options.report_period.count() / 1000.0,
            c.session.budget().droppedFrames(), con->get_buffered_amount(),
            c.session.budget().maxBytes());
      }
      const std::uint64_t q = queue.dropped();
      if (q != reported_queue_dropped) {
        spdlog::warn("{} samples dropped by the full hand-off queue ({} in all)",
                     q - reported_queue_dropped, q);
        reported_queue_dropped = q;
      }
    } catch (...) {
    }
  }

  void armTime() {
    time_timer.expires_after(options.time_period);
    time_timer.async_wait([this](const asio::error_code& ec) {
      if (ec || stopping) return;
      sendTime();
      armTime();
    });
  }

  void armReport() {
    report_timer.expires_after(options.report_period);
    report_timer.async_wait([this](const asio::error_code& ec) {
      if (ec || stopping) return;
      report();
      armReport();
    });
  }

  void shutDown() {
    stopping = true;
    time_timer.cancel();
    report_timer.cancel();
    websocketpp::lib::error_code ec;
    ws.stop_listening(ec);
    for (auto& [h, c] : clients) ws.close(h, close_code::going_away, "bridge stopping", ec);
  }
};

BridgeServer::BridgeServer(BridgeServerOptions options, std::vector<Channel> channels) {
  options.validate();
  impl_ = std::make_unique<Impl>(std::move(options), std::move(channels));
  impl_->setUp();
  port_ = impl_->listen();
  impl_->armTime();
  impl_->armReport();
  impl_->thread = std::thread([this] {
    for (;;) {
      try {
        impl_->io.run();
        return;
      } catch (const std::exception& e) {
        spdlog::error("bridge: I/O thread: {}", e.what());
      }
    }
  });
}

BridgeServer::~BridgeServer() {
  asio::post(impl_->io, [this] { impl_->shutDown(); });
  // Closing handshakes get a second; a client that does not answer is cut off.
  asio::steady_timer deadline(impl_->io);
  asio::post(impl_->io, [this, &deadline] {
    deadline.expires_after(std::chrono::seconds(1));
    deadline.async_wait([this](const asio::error_code&) { impl_->io.stop(); });
  });
  if (impl_->thread.joinable()) impl_->thread.join();
  const BridgeCounters t = counters();
  spdlog::info(
      "bridge: {} clients; {} samples from DDS, {} dropped by the hand-off queue; "
      "{} messages sent, {} dropped for slow clients; {} clients refused or "
      "disconnected for bad input",
      t.clients, t.offered, t.queue_dropped, t.sent, t.client_dropped, t.refused);
}

void BridgeServer::offer(OutgoingSample sample) noexcept {
  try {
    const SampleQueue::Push p = impl_->queue.push(std::move(sample));
    impl_->count([&](BridgeCounters& t) {
      ++t.offered;
      if (p == SampleQueue::Push::kDropped) ++t.queue_dropped;
    });
    if (p == SampleQueue::Push::kQueuedFirst) asio::post(impl_->io, [this] { impl_->dispatch(); });
  } catch (...) {
    impl_->count([](BridgeCounters& t) {
      ++t.offered;
      ++t.queue_dropped;
    });
  }
}

BridgeCounters BridgeServer::counters() const noexcept {
  std::lock_guard<std::mutex> lock(impl_->counters_mutex);
  return impl_->totals;
}

}  // namespace flexarm::bridge
