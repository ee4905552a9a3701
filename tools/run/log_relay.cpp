#include "run/log_relay.hpp"

#include <fstream>
#include <string>
#include <utility>

namespace flexarm::run {

LogRelay::LogRelay(std::filesystem::path file, std::FILE* to, std::chrono::milliseconds period,
                   std::string prefix)
    : file_(std::move(file)), to_(to), period_(period), prefix_(std::move(prefix)) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file_, ec);
  if (!ec) offset_ = size;
  thread_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(stop_mutex_);
    while (!stop_cv_.wait_for(lock, period_, [this] { return stop_; })) {
      lock.unlock();
      pump();
      lock.lock();
    }
  });
}

LogRelay::~LogRelay() { stop(); }

std::size_t LogRelay::pump(bool partial) noexcept {
  try {
    std::lock_guard<std::mutex> lock(mutex_);
    std::ifstream in(file_, std::ios::binary);
    if (!in) return 0;
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0 || static_cast<std::uintmax_t>(size) <= offset_) return 0;
    std::string text(static_cast<std::size_t>(size) - offset_, '\0');
    in.seekg(static_cast<std::streamoff>(offset_));
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
    if (!partial) {
      const auto end = text.rfind('\n');
      text.resize(end == std::string::npos ? 0 : end + 1);
    }
    if (text.empty()) return 0;
    if (prefix_.empty()) {
      std::fwrite(text.data(), 1, text.size(), to_);
    } else {
      std::string out;
      out.reserve(text.size() + prefix_.size() * 8);
      for (char c : text) {
        if (line_start_) out += prefix_;
        out += c;
        line_start_ = c == '\n';
      }
      std::fwrite(out.data(), 1, out.size(), to_);
    }
    std::fflush(to_);
    offset_ += text.size();
    return text.size();
  } catch (...) {
    return 0;
  }
}

void LogRelay::stop() noexcept {
  if (thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(stop_mutex_);
      stop_ = true;
    }
    stop_cv_.notify_all();
    thread_.join();
  }
  pump(true);
}

}  // namespace flexarm::run
