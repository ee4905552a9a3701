#pragma once
// A raw WebSocket client over a TCP socket, for the bridge's end-to-end tests: it sends exactly
// the bytes a test wants (a wrong subprotocol, garbage, huge or binary frames) and can stop
// reading altogether, which no WebSocket library lets a client do. Client frames are masked as
// RFC 6455 requires; server frames are read unmasked. Loopback only.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>

namespace flexarm::e2e {

class RawWsClient {
 public:
  RawWsClient() = default;
  ~RawWsClient() { close(); }
  RawWsClient(const RawWsClient&) = delete;
  RawWsClient& operator=(const RawWsClient&) = delete;

  // Connects to 127.0.0.1:port, retrying until `timeout`. receive_buffer > 0: SO_RCVBUF set
  // before connecting (a small one makes a client that never reads stall the server soon).
  bool connect(int port, std::chrono::milliseconds timeout, int receive_buffer = 0) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
      if (receive_buffer > 0)
        ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_port = htons(static_cast<std::uint16_t>(port));
      a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) return true;
      ::close(fd_);
      fd_ = -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }

  // Sends an HTTP request (a GET of `target`, with the WebSocket upgrade when `subprotocol` is
  // set, "" for an upgrade without one) and returns the response head (up to the blank line);
  // "" on failure.
  std::string request(const std::string& target, const std::optional<std::string>& subprotocol,
                      bool upgrade = true) {
    std::string req = "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n";
    if (upgrade) {
      req +=
          "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
          "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";
      if (subprotocol && !subprotocol->empty())
        req += "Sec-WebSocket-Protocol: " + *subprotocol + "\r\n";
    }
    req += "\r\n";
    if (!sendAll(req)) return "";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (buffer_.find("\r\n\r\n") == std::string::npos) {
      if (!fill(deadline)) return "";
    }
    const std::size_t end = buffer_.find("\r\n\r\n") + 4;
    std::string head = buffer_.substr(0, end);
    buffer_.erase(0, end);
    return head;
  }

  // The body of an HTTP response whose head said Content-Length (read after request()).
  std::string body(const std::string& head) {
    const std::size_t at = head.find("Content-Length: ");
    if (at == std::string::npos) return "";
    const std::size_t n = std::stoul(head.substr(at + 16));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (buffer_.size() < n && fill(deadline)) {
    }
    return buffer_.substr(0, std::min(n, buffer_.size()));
  }

  // One masked frame (FIN set) with `opcode` (1 text, 2 binary, 8 close). False when the
  // socket refused it (the server may have closed already).
  bool sendFrame(std::uint8_t opcode, const std::string& payload) {
    std::string f;
    f.push_back(static_cast<char>(0x80 | opcode));
    const std::size_t n = payload.size();
    if (n < 126) {
      f.push_back(static_cast<char>(0x80 | n));
    } else if (n < 65536) {
      f.push_back(static_cast<char>(0x80 | 126));
      f.push_back(static_cast<char>(n >> 8));
      f.push_back(static_cast<char>(n & 0xff));
    } else {
      f.push_back(static_cast<char>(0x80 | 127));
      for (int i = 7; i >= 0; --i) f.push_back(static_cast<char>((n >> (8 * i)) & 0xff));
    }
    const unsigned char mask[4] = {0x12, 0x34, 0x56, 0x78};
    f.append(reinterpret_cast<const char*>(mask), 4);
    for (std::size_t i = 0; i < n; ++i) f.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
    return sendAll(f);
  }

  struct Frame {
    std::uint8_t opcode = 0;
    std::string payload;
  };
  // The next server frame within `timeout`; nullopt on timeout, EOF or error.
  std::optional<Frame> readFrame(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (buffer_.size() >= 2) {
        const auto b1 = static_cast<std::uint8_t>(buffer_[1]);
        std::size_t len = b1 & 0x7f, header = 2;
        if (len == 126) header = 4;
        if (len == 127) header = 10;
        if (buffer_.size() >= header) {
          if (len == 126)
            len = (static_cast<std::uint8_t>(buffer_[2]) << 8) |
                  static_cast<std::uint8_t>(buffer_[3]);
          if (len == 127) {
            len = 0;
            for (int i = 0; i < 8; ++i)
              len = (len << 8) | static_cast<std::uint8_t>(buffer_[2 + i]);
          }
          if (buffer_.size() >= header + len) {
            Frame f{static_cast<std::uint8_t>(buffer_[0] & 0x0f), buffer_.substr(header, len)};
            buffer_.erase(0, header + len);
            return f;
          }
        }
      }
      if (!fill(deadline)) return std::nullopt;
    }
  }

  // Reads frames until a close frame (its code), EOF or a reset (0), or `timeout` (-1).
  // `text` collects the text frames read meanwhile.
  int waitForClose(std::chrono::milliseconds timeout, std::string* text = nullptr) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      const std::optional<Frame> f = readFrame(left);
      if (!f) return eof_ ? 0 : -1;
      if (f->opcode == 1 && text) *text += f->payload + "\n";
      if (f->opcode == 8)
        return f->payload.size() >= 2 ? (static_cast<std::uint8_t>(f->payload[0]) << 8) |
                                            static_cast<std::uint8_t>(f->payload[1])
                                      : 1005;
    }
    return -1;
  }

  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  bool sendAll(const std::string& s) {
    std::size_t off = 0;
    while (off < s.size()) {
      const ssize_t n = ::send(fd_, s.data() + off, s.size() - off, MSG_NOSIGNAL);
      if (n <= 0) return false;
      off += static_cast<std::size_t>(n);
    }
    return true;
  }

  bool fill(std::chrono::steady_clock::time_point deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0 || fd_ < 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    char buf[65536];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      eof_ = true;
      return false;
    }
    buffer_.append(buf, static_cast<std::size_t>(n));
    return true;
  }

  int fd_ = -1;
  bool eof_ = false;
  std::string buffer_;
};

}  // namespace flexarm::e2e
